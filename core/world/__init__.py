"""The MicroPsi terrain world: terrain, objects, agents with bodies, physics, plant growth."""

from .actions import ACTIONS, DATATARGETS, FAILURE, GRID_MOVES, SUCCESS, WHEELS, ActionResult
from .adapter import THRESHOLD, Mailbox, WorldAdapter
from .agents import BodyState, heading_in_pi
from .config import WorldConfig
from .contract import Controller, WorldSpec
from .errors import WorldError, WorldFileError
from .growth import GrowthState, PlantGrowth, grow
from .island import DEFAULT_KINDS, default_world, generate_island
from .objects import Effect, ObjectKind, Part
from .persistence import dumps, load_world, load_world_model, parse_world_text, save_world
from .runner import AsyncRunner, Lockstep, run_agent
from .sensing import datasource_names
from .terrain import DEFAULT_TERRAIN_TYPES, Terrain, TerrainType
from .world import World

__all__ = [
    "ACTIONS",
    "DATATARGETS",
    "DEFAULT_KINDS",
    "DEFAULT_TERRAIN_TYPES",
    "FAILURE",
    "GRID_MOVES",
    "SUCCESS",
    "THRESHOLD",
    "WHEELS",
    "ActionResult",
    "AsyncRunner",
    "BodyState",
    "Controller",
    "Effect",
    "GrowthState",
    "Mailbox",
    "Lockstep",
    "ObjectKind",
    "Part",
    "PlantGrowth",
    "Terrain",
    "TerrainType",
    "World",
    "WorldAdapter",
    "WorldConfig",
    "WorldError",
    "WorldFileError",
    "WorldSpec",
    "datasource_names",
    "default_world",
    "dumps",
    "generate_island",
    "grow",
    "heading_in_pi",
    "load_world",
    "load_world_model",
    "parse_world_text",
    "run_agent",
    "save_world",
]
