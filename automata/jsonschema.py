"""A JSON Schema (draft 2020-12) for task files, for editors: completion of keys, skill
and detector names, and inline errors, through yaml-language-server's modeline
``# yaml-language-server: $schema=<path or URL>``.

It is generated from the loader's own tables (keys, skills and their parameters,
detector kinds), so it cannot drift from what ``load_task`` accepts; what a schema cannot
say (units that fit the quantity, names that resolve, reachability) stays with
``chamfer validate``.
"""

from __future__ import annotations

from ..skills import MODIFIERS
from ..skills import REGISTRY as SKILLS
from . import detectors as det
from .. import laws, robots
from .loader import EXPECT_KEYS, SCENARIO_KEYS, STATISTICAL_KEYS, TOP_KEYS
from .robot_values import ROBOT_VALUES
from .scene import COLLISIONS, FIXTURE_KEYS, PART_KEYS, SCENE_KEYS, SOURCES, UNCERTAINTY, UNITS
from .signals import ALL_AXES
from .states import BEHAVIOUR_KEYS, DIRECTIONS, HISTORY, STATE_KEYS, TRANSITION_KEYS

VALUE = {"description": "a number, or a value with units such as '30 N', '11 mm', '20 ms'",
         "type": ["number", "string"]}
EXPR = {"description": "an expression (restricted: arithmetic, comparisons, and/or/not, "
                       "abs min max clip len norm, in)", "type": ["string", "number", "boolean"]}
GAIN = {"description": "a value with units such as '4000 N/m', or an expression over the "
                       "variables, robot values among them: 'min(4000 N/m, 0.8 * push_x / 14 mm)'",
        "type": ["number", "string"]}
FORCE = {"description": "a value with units such as '-20 N', or an expression over the variables, "
                        "robot values among them: '-press' with press set from max_force",
         "type": ["number", "string"]}
NAME = {"type": "string", "pattern": "^[A-Za-z][A-Za-z0-9_]*$"}
ACTIONS = {"description": "assignments (z0 = z, layer += 1) and reset(state)",
           "oneOf": [{"type": "string"}, {"type": "array", "items": {"type": "string"}}]}


def _law_names() -> list[str]:
    return [*laws.LAWS, *laws.ALIASES]


def _law_param(p) -> dict:
    """A law parameter (chamfer/laws.py) as the schema describes it."""
    if p.quantity == "bool":
        return {"type": "boolean", "description": p.doc}
    if p.quantity == "choice":
        return {"enum": list(p.choices), "description": p.doc}
    return dict(VALUE, description=f"{p.doc} ({p.quantity})")


def _law_params() -> dict:
    """Every law's parameters (the loader checks them against the law named by ``type``)."""
    return {k: _law_param(p) for law in laws.LAWS for k, p in laws.params_of(law).items()}


def _obj(props: dict, required=(), extra=False) -> dict:
    out = {"type": "object", "properties": props, "additionalProperties": extra}
    if required:
        out["required"] = list(required)
    return out


def _axes(value=VALUE) -> dict:
    return _obj({a: value for a in ALL_AXES})


def _skill_params(name, table=SKILLS) -> dict:
    props = {}
    for k, p in table[name].params.items():
        if p.choices:
            props[k] = {"enum": list(p.choices), "description": p.doc}
        elif p.quantity == "axis":
            props[k] = {"enum": list(ALL_AXES), "description": p.doc}
        elif p.quantity == "direction":
            props[k] = {"enum": list(DIRECTIONS), "description": p.doc}
        else:
            props[k] = dict(EXPR, description=f"{p.doc} ({p.quantity})")
    return _obj(props)


def _behaviour() -> dict:
    props = {"use": {"type": "string", "description": "a template of 'behaviours:'"},
             "skill": {"enum": sorted(SKILLS)}, "params": {"type": "object"},
             "force": _axes(FORCE), "stiffness": _axes(GAIN), "damping": _axes(GAIN),
             "max_spring_force": dict(_axes(GAIN), description=(
                 "the most the spring may pull with on each axis (N; N*m on a rotation), a value "
                 "or an expression such as '0.8 * push_x' with push_x: {robot: max_force.x}: "
                 "beyond it the attractor is held cap / stiffness from the tool"))}
    props |= {mod: _skill_params(mod, MODIFIERS) for mod in MODIFIERS}
    assert set(props) == set(BEHAVIOUR_KEYS)
    per_skill = [{"if": {"properties": {"skill": {"const": n}}, "required": ["skill"]},
                  "then": {"properties": {"params": _skill_params(n)}}} for n in sorted(SKILLS)]
    return dict(_obj(props), allOf=per_skill)


def _detector() -> dict:
    keys = sorted({k for cls in det.REGISTRY.values() for k in cls.keys} | {"kind"})
    props = {k: EXPR for k in keys}
    props["kind"] = {"enum": list(det.REGISTRY)}
    for cls in det.REGISTRY.values():  # a declared kind's keys say what they are
        for k, p in cls.params.items():
            props[k] = dict(EXPR, description=f"{cls.kind}: {p.doc} ({p.quantity})")
    for k in ("all", "any"):
        props[k] = {"type": "array", "items": {"type": "string"}, "minItems": 2}
    return dict(_obj(props), description="; ".join(
        f"{k}: {', '.join(c.keys)}" for k, c in det.REGISTRY.items()))


def _scene_file(keys) -> dict:
    """A scene's fixture or part from the user's own file (automata/scene.py, docs/parts.md)."""
    types = {"units": {"enum": list(UNITS)}, "collision": {"enum": list(COLLISIONS)},
             "sectors": {"type": "integer", "minimum": 3, "maximum": 720},
             "at": {"type": "array", "items": VALUE, "minItems": 3, "maxItems": 3},
             "uncertainty": _obj({k: VALUE for k in UNCERTAINTY}),
             "color": {"type": "array", "items": {"type": "number", "minimum": 0, "maximum": 1},
                       "minItems": 3, "maxItems": 4}}
    props = {k: {"type": "string"} if k in SOURCES else types.get(k, VALUE) for k in keys}
    return dict(_obj(props), oneOf=[{"required": [src]} for src in SOURCES])


def task_schema() -> dict:
    transition = _obj({"on": {"type": "string"}, "if": EXPR, "do": ACTIONS, "to": {"type": "string"},
                       "resume": {"type": "boolean"}, "history": {"enum": list(HISTORY)},
                       "priority": {"type": "integer"}}, required=("on", "to"))
    assert set(transition["properties"]) == set(TRANSITION_KEYS)
    choice = _obj({"if": EXPR, "to": {"type": "string"}}, required=("to",))
    state = _obj({"behaviour": {"oneOf": [{"type": "string"}, {"$ref": "#/$defs/behaviour"}]},
                  "transitions": {"type": "array", "items": {"$ref": "#/$defs/transition"}},
                  "final": {"type": "boolean"},
                  "states": {"type": "object", "additionalProperties": {"$ref": "#/$defs/state"}},
                  "initial": {"oneOf": [{"type": "string"}, {"type": "array", "items": choice}]},
                  "entry": ACTIONS, "exit": ACTIONS,
                  "controller": {"enum": _law_names()}})
    assert set(state["properties"]) == set(STATE_KEYS)
    # an expectation: one for every robot, or one per robot ({adeptone: 19 s, kinova: 40 s})
    def per_robot(one: dict) -> dict:
        return {"oneOf": [one, _obj({r: one for r in [*robots.ROBOTS, *robots.ALIASES]})]}

    bound, names = per_robot(VALUE), per_robot({"type": "array", "items": {"type": "string"}})
    expect = _obj({"outcome": per_robot({"enum": ["accept", "fault"]}), "time_below": bound,
                   "peak_force_below": bound, "visited": names, "events": names,
                   # with trials: N (a statistical scenario)
                   "success_rate": _obj({"at_least": {"type": "number", "minimum": 0, "maximum": 1},
                                         "confidence": {"type": "number", "exclusiveMinimum": 0,
                                                        "exclusiveMaximum": 1}}, required=("at_least",)),
                   "time_mean_below": bound, "time_p95_below": bound,
                   "exact": per_robot({"type": "boolean"}),
                   "paths": per_robot({"type": "object", "additionalProperties": False,   # seed -> path
                                       "patternProperties": {"^[0-9]+$": names["oneOf"][0]}})})
    assert set(expect["properties"]) == set(EXPECT_KEYS + STATISTICAL_KEYS)
    scenario = _obj({"name": {"type": "string"}, "seed": {"type": "integer"},
                     "trials": {"type": "integer", "minimum": 1},
                     "seeds": {"type": "array", "items": {"type": "integer"}},
                     "params": {"type": "object"}, "expect": expect,
                     "inject": {"type": "array", "items": _obj(
                         {"at": VALUE, "for": VALUE, "signal": {"enum": ["fx", "fy", "fz", "tx", "ty", "tz"]},
                          "value": VALUE, "add": VALUE}, required=("at", "signal"))}},
                    required=("name",))
    assert set(scenario["properties"]) == set(SCENARIO_KEYS)
    top = {
        "name": {"type": "string"},
        "description": {"type": "string"},
        "robot": {"enum": [*robots.ROBOTS, *robots.ALIASES]},
        "controller": _obj({"type": {"enum": _law_names()}, "stiffness": _axes(),
                            "damping": _axes(), "params": _obj(_law_params())} | _law_params(),
                           required=("type", "stiffness", "damping")),
        "scene": _obj({"fixture": {"oneOf": [{"type": "string"}, _scene_file(FIXTURE_KEYS)]},
                       "part": _scene_file(PART_KEYS), "seed": {"type": "integer"},
                       "params": {"type": "object", "additionalProperties": VALUE}}),
        "task_frame": _obj({"origin": {"type": "array", "items": VALUE, "minItems": 3, "maxItems": 3},
                            "yaw": VALUE}),
        "start": _axes(),
        "variables": {"type": "object", "propertyNames": NAME, "additionalProperties": {
            "description": "a number, a value with units, true/false, a string, a list, "
                           "{scene: <scene parameter>} to start from the scene's value, or "
                           "{robot: <robot value>} from the robot at the start pose",
            "anyOf": [{"type": ["number", "string", "boolean", "array"]},
                      _obj({"scene": {"type": "string"}}, required=("scene",)),
                      _obj({"robot": {"enum": list(ROBOT_VALUES)}}, required=("robot",))]}},
        "detectors": {"type": "object", "propertyNames": NAME,
                      "additionalProperties": {"$ref": "#/$defs/detector"}},
        "behaviours": {"type": "object", "propertyNames": NAME,
                       "additionalProperties": {"$ref": "#/$defs/behaviour"}},
        "initial": {"type": "string"},
        "states": {"type": "object", "propertyNames": NAME,
                   "additionalProperties": {"$ref": "#/$defs/state"}},
        "scenarios": {"type": "array", "items": scenario},
        "max_time": VALUE,
        "include": {"oneOf": [{"type": "string"}, {"type": "array", "items": {"type": "string"}}]},
    }
    assert set(top) == set(TOP_KEYS) and set(top["scene"]["properties"]) == set(SCENE_KEYS)
    schema = _obj(top, required=("robot", "controller", "initial", "states"))
    schema.update({"$schema": "https://json-schema.org/draft/2020-12/schema",
                   "$id": "https://chamfer.dev/task.schema.json", "title": "Chamfer task file",
                   "$defs": {"behaviour": _behaviour(), "detector": _detector(),
                             "transition": transition, "state": state}})
    return schema
