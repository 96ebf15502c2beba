"""The file formats: instances (YAML/JSON), MovingAI maps and scenarios, plans, visualiser export.

Every reader raises :class:`~dmapf.errors.BadInput` naming the file, the line where the format
gives one, the field and the problem; none lets a traceback through for malformed input.
"""

from dmapf.io.instance import (
    dump_instance,
    dumps_instance,
    instance_from_dict,
    instance_to_dict,
    load_instance,
)
from dmapf.io.movingai import ScenEntry, instance_from_scenario, read_map, read_scen, write_map, write_scen
from dmapf.io.plan import dump_plan, dumps_plan, load_plan, plan_from_dict, plan_to_dict
from dmapf.io.visualizer import visualizer_text, write_visualizer

__all__ = [
    "ScenEntry",
    "dump_instance",
    "dump_plan",
    "dumps_instance",
    "dumps_plan",
    "instance_from_dict",
    "instance_from_scenario",
    "instance_to_dict",
    "load_instance",
    "load_plan",
    "plan_from_dict",
    "plan_to_dict",
    "read_map",
    "read_scen",
    "visualizer_text",
    "write_map",
    "write_scen",
    "write_visualizer",
]
