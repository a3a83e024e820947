"""Motivated agents (paper §2, §4.3): urges, modulators, protocol memory, planning."""

from .agent import Agent, place_agent
from .build import DEFAULT_NET, build_agent_net
from .memory import ProtocolMemory, Situation, perceive
from .motivation import MODULATORS, URGES, Motivation
from .planner import Plan, Step, automatism, make_plan, search
from .runs import RandomAgent, island, run_agent

__all__ = [
    "DEFAULT_NET",
    "MODULATORS",
    "URGES",
    "Agent",
    "Motivation",
    "Plan",
    "ProtocolMemory",
    "RandomAgent",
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
