"""Developer tools: the API reference generator and the tutorial's screenshots."""
