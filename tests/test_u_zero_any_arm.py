"""The U-zero workflow with gear compensation on every catalogue arm: the joint sweeps that measure
the gear must set themselves up from the arm's geometry and roles alone (a long sweep within the
gauge travel, a base ball the lever never reaches level, a base-ball move that misses by more than
the travel), the coarse sweep must size itself to the arm, and the elbow datum must come out within
0.002 deg on every one of ten seeds."""

import numpy as np
import pytest

from ballbar_lab.model import catalogue
from ballbar_lab.model.errormodel import ErrorModel, GearError
from ballbar_lab.procedures.contouring import find_u_zero
from ballbar_lab.procedures.source import virtual_source
from ballbar_lab.procedures.sweep_model import sized_coarse_offsets_deg

SEEDS = range(10)


def errors_for(arm, seed):
    shoulder, elbow = arm.role("shoulder"), arm.role("elbow")
    rng = np.random.default_rng(100 + seed)
    datum = float(rng.uniform(-0.12, 0.12))
    gear = GearError((72.0, 120.0), (0.004, 0.003), tuple(rng.uniform(0.0, 360.0, 2)))
    return datum, ErrorModel(datum_deg={elbow: datum}, gear={shoulder: gear, elbow: gear},
                             backlash_deg={shoulder: 0.001, elbow: 0.001})


@pytest.mark.parametrize("name", catalogue.names())
def test_u_zero_with_gear_compensation_on_every_arm(name):
    arm = catalogue.robot(name)
    shoulder, elbow = arm.role("shoulder"), arm.role("elbow")
    found, jogged, widths = [], 0, set()
    for seed in SEEDS:
        datum, errors = errors_for(arm, seed)
        r = find_u_zero(virtual_source(seed, robot=arm, errors=errors), n_samples=1200,
                        gear_joints=(shoulder, elbow), sweep_kw={"speed_deg_s": 4.0})
        assert set(r.joint_sweeps) == {shoulder, elbow}
        assert np.allclose(r.coarse.offsets_deg, sized_coarse_offsets_deg(arm, r.reference.analysis.band_mm))
        widths.add(float(r.coarse.offsets_deg[-1]))
        jogged += any("jogged" in t.message for t in r.joint_sweeps.values())
        found.append(r.datum_error_deg - datum)
    assert np.abs(found).max() < 0.002, np.round(found, 5)
    if name in ("fanuc_like", "ur5"):  # the paper's sweep where a 0.3 deg datum fits; narrower elsewhere
        assert widths == {0.5}
    else:
        assert max(widths) < 0.5
    if name == "fanuc_like":  # W's sweep moves the base ball 431 mm down and back: U's set-up can miss by more than the travel
        assert jogged >= 1
