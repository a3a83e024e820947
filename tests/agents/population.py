"""A world with six agents of mixed kinds, for the many-agents tests (in process, async, Ray)."""

from __future__ import annotations

from core.agents import DEFAULT_NET
from core.agents.reflexes import forager_net, grazer_net, seeker_net
from core.agents.simulation import Simulation, mind
from core.world import WorldConfig, default_world

# Water is the body level that only time changes here: no drinking within the runs below
# (nobody is thirsty yet) and no cost of moving, so after n rounds it is 1 - n * WATER_DECAY.
WATER_DECAY = 0.0008
CONFIG = WorldConfig(water_decay=WATER_DECAY, move_water_cost=0.0)

KINDS = ("motivated", "motivated", "net", "net", "net", "net")
NET_STEPS = (1, 1, 1, 3, 1, 2)


def mixed(seed: int = 0) -> Simulation:
    """Two motivated agents (grid), two grazers (wheels, one stepping its net 3 times per
    round), a grid forager and a wheeled seeker (2 net steps per round) on the island."""
    world = default_world()
    world.config = CONFIG
    world.reset(seed)
    locomotion = ("grid", "grid", "wheels", "wheels", "grid", "wheels")
    ids = [world.add_agent(locomotion=lo) for lo in locomotion]
    sim = Simulation(world)
    nets = [DEFAULT_NET, DEFAULT_NET, grazer_net(), grazer_net(), forager_net(), seeker_net()]
    for k, (aid, net) in enumerate(zip(ids, nets, strict=True)):
        sim.add(aid, mind(KINDS[k], net, name=f"m{k}", seed=seed + k, net_steps=NET_STEPS[k]))
    return sim
