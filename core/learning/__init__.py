"""Learning on the node net: KBANN, Hopfield graph matching, prototypes and accommodation."""
