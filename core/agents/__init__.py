"""Agents (paper §2, §4.3): motivated agents (urges, modulators, protocol memory, planning),
reflex nets, and ``Simulation``: a world file's agents running in lock-step."""

from .agent import Agent, place_agent
from .build import DEFAULT_NET, build_agent_net
from .memory import ProtocolMemory, Situation, perceive
from .motivation import (
    MODULATORS,
    MOTIVATIONAL_DATASOURCES,
    MOTIVATIONAL_DATATARGETS,
    URGES,
    Motivation,
)
from .planner import Plan, Step, automatism, make_plan, search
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
    "Simulation",
    "Situation",
    "Step",
    "automatism",
    "build_agent_net",
    "island",
    "make_plan",
    "perceive",
    "place_agent",
    "run_agent",
    "search",
]
