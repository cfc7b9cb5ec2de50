"""The worker function of docs/python.md's cluster example, importable by worker processes."""

import json
import pathlib

import clunk

MODEL = json.loads(
    (pathlib.Path(__file__).resolve().parents[3] / "fixtures" / "ip_tip.json").read_text()
)


def run(torque):
    variant = json.loads(json.dumps(MODEL))
    variant["loads"][0]["signal"]["values"][1] = torque
    variant["output"] = {"every": 0}
    mesh = clunk.simulate(variant).meshes[0]
    back = sum(1 for e in mesh["episodes"] if e["impact"] and e["flank"] < 0)
    return {"torque": torque, "back_impacts": back, "max_force": mesh["max_force"]}
