"""Agents (paper §1, §2, §4, §4.3): motivated agents (grounded perception, urges, modulators,
protocol memory, planning, signalling), reflex nets, and ``Simulation``: a world file's agents
running in lock-step."""

from .agent import Agent, place_agent
from .build import DEFAULT_NET, build_agent_net
from .memory import ProtocolMemory, Situation
from .motivation import (
    MODULATORS,
    MOTIVATIONAL_DATASOURCES,
    MOTIVATIONAL_DATATARGETS,
    URGES,
    Motivation,
)
from .planner import Plan, Step, automatism, make_plan, search
from .recognition import Recogniser, Recognition
from .runs import RandomAgent, island, run_agent
from .simulation import Simulation

__all__ = [
    "DEFAULT_NET",
    "MODULATORS",
    "MOTIVATIONAL_DATASOURCES",
    "MOTIVATIONAL_DATATARGETS",
    "URGES",
    "Agent",
    "Motivation",
    "Plan",
    "ProtocolMemory",
    "RandomAgent",
    "Recogniser",
    "Recognition",
    "Simulation",
    "Situation",
    "Step",
    "automatism",
    "build_agent_net",
    "island",
    "make_plan",
    "place_agent",
    "run_agent",
    "search",
]
