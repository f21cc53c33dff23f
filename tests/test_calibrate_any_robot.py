"""The paper's whole route, ``calibrate(virtual_source(seed, robot=R, errors=E))``, on every catalogue
arm: the bend (beta) datum by the trammel, the roll (gamma) datum by its trammel, the elbow (U) datum
by the gear-compensated U sweep, each remastered; and every step of the route actually ran."""

import warnings
from collections import Counter

import numpy as np
import pytest

from ballbar_lab.calibration import calibrate
from ballbar_lab.procedures.sweep_model import coarse_u_offsets_deg
from ballbar_lab.errors import PlanError
from ballbar_lab.model import catalogue
from ballbar_lab.model.errormodel import ErrorModel
from ballbar_lab.procedures import virtual_source
from ballbar_lab.procedures.trammel import trammel_setup
from ballbar_lab.virtual.datasets import example_errors


def errors_for(arm, seed):
    """The example errors of data/ on this arm's roles (gear and backlash on shoulder and elbow, the
    15 um beta-gamma offset), with datums drawn per seed."""
    rng = np.random.default_rng(100 + seed)
    base = example_errors(arm)
    datum = {arm.role("wrist_bend"): float(rng.uniform(0.2, 0.45) * rng.choice([-1, 1])),
             arm.role("wrist_roll"): float(rng.uniform(0.1, 0.25) * rng.choice([-1, 1])),
             arm.role("elbow"): float(rng.uniform(0.05, 0.12) * rng.choice([-1, 1]))}
    return ErrorModel(datum_deg=datum, geometry=base.geometry, gear=base.gear, backlash_deg=base.backlash_deg)


@pytest.mark.parametrize("seed", (0, 1))
@pytest.mark.parametrize("name", catalogue.names())
def test_calibrate_remasters_bend_roll_and_elbow_on_every_arm(name, seed):
    arm = catalogue.robot(name)
    errors = errors_for(arm, seed)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # travel warnings of the 80 % mark are expected
        report = calibrate(virtual_source(seed, robot=arm, errors=errors))
    bend, roll, elbow = arm.role("wrist_bend"), arm.role("wrist_roll"), arm.role("elbow")
    found, given = report.found_deg, errors.datum_deg
    assert set(found) == {bend, roll, elbow}
    assert abs(found[bend] - given[bend]) < 0.001
    assert abs(found[roll] - given[roll]) < 0.001
    # the U sweep sees the offset as a U zero change (CalibrationReport.offset_u_equivalent_deg)
    assert abs(found[elbow] - given[elbow] - report.offset_u_equivalent_deg) < 0.002
    # the offset s as the model's roll-row a_mm, with the sign this arm's frames give it
    table = report.table()
    offset = f"geometry a_mm.{roll}"
    assert table.loc[offset, "found"] == pytest.approx(errors.geometry[f"a_mm.{roll}"], abs=0.001)
    for j in (bend, roll, elbow):
        assert table.loc[f"datum {j}", "found"] == found[j]
        assert table.loc[f"datum {j}", "remastering applied"] == pytest.approx(-found[j])
        assert abs(report.as_left.datum_deg[j] - (given[j] - found[j])) < 1e-12
    assert_no_step_skipped(report, arm)


def assert_no_step_skipped(report, arm):
    """Every step of the route left its runs and its result: a route that quietly dropped one fails."""
    runs = Counter((step, run.procedure) for step, run in report.runs)
    for step_procedure in [("as found", "circle"), ("wrist trammel", "gamma_turn"),
                           ("wrist trammel", "beta_trammel"), ("wrist trammel", "offset_trammel"),
                           ("wrist trammel", "gamma_trammel"), ("U zero sweep", "circle"),
                           ("U zero sweep", "joint_sweep"), ("as left", "circle"), ("as left", "gamma_turn"),
                           ("as left", "beta_trammel"), ("as left", "gamma_trammel")]:
        assert runs[step_procedure] >= 1, step_procedure
    assert runs[("wrist trammel", "offset_trammel")] == 2        # the arcs at both bend angles
    assert runs[("wrist trammel", "gamma_trammel")] == 2         # the roll turns at U0 +- tilt
    w, u = report.wrist, report.u_zero
    assert w.centring.converged and w.remastered and w.beta.offset is not None
    assert len(u.coarse.tests) == 5 and len(u.fine.tests) == 6 and u.coarse_sweep is not None
    assert set(u.joint_sweeps) == {arm.role("shoulder"), arm.role("elbow")} and set(u.gear) == set(u.joint_sweeps)
    assert runs[("U zero sweep", "circle")] >= 1 + 5 + 6          # reference, coarse, fine
    # the as-left checks read what a remastered wrist should
    assert abs(report.check_beta.datum_error_deg) < 0.001 and abs(report.check_gamma.datum_error_deg) < 0.001
    assert report.after_compensated.band_mm < 0.1 * report.before.analysis.band_mm


def test_offset_sign_follows_the_model():
    """s is the roll row's -a_mm on the paper's arm and +a_mm on the others (their roll frame's x axis
    points along the ball's arm); the every-arm test above checks the found a_mm against the given."""
    signs = {name: trammel_setup(catalogue.robot(name)).a_mm_per_offset for name in catalogue.names()}
    assert signs == {"fanuc_like": -1.0, "irb140": 1.0, "kr_class": 1.0, "ur5": 1.0}


def test_coarse_u_sweep_is_sized_to_the_arm():
    # the paper's +-0.5 deg where a 0.3 deg datum keeps every circle inside the sync window
    for name in ("fanuc_like", "ur5"):
        assert coarse_u_offsets_deg(catalogue.robot(name)) == (-0.5, -0.25, 0.0, 0.25, 0.5)
    kr = catalogue.robot("kr_class")   # its ~1 m lever: narrower, and refused for a datum it cannot straddle
    narrow = coarse_u_offsets_deg(kr, 0.12)
    assert 0.12 * 1.5 < narrow[-1] < 0.5
    with pytest.raises(PlanError, match="too large for the coarse U sweep on 'kr_class'.*sync window"):
        coarse_u_offsets_deg(kr, 0.3)


def test_a_wrist_without_the_trammel_geometry_is_refused_with_the_reason():
    from dataclasses import replace

    from ballbar_lab.model.robot import RobotModel

    arm = catalogue.robot("irb140")
    # the bend axis moved 5 mm off the roll axis: not a roll-bend wrist whose axes meet
    bent = RobotModel.from_dh(arm.a_mm[:3] + (5.0,) + arm.a_mm[4:], arm.alpha_deg, arm.d_mm, arm.offset_deg,
                              joint_names=arm.joint_names, tool_mm=arm.tool_mm)
    bent = replace(bent, roles=arm.roles, limits_deg=arm.limits_deg, speeds_deg_s=arm.speeds_deg_s)
    with pytest.raises(PlanError, match="axes pass 5.000 mm apart; the beta trammel needs axes that meet"):
        calibrate(virtual_source(0, robot=bent, errors=ErrorModel()))


def test_a_u_datum_too_large_for_the_arms_sync_window_is_refused_with_the_reason():
    kr = catalogue.robot("kr_class")
    errors = ErrorModel(datum_deg={kr.role("elbow"): 0.4})
    with pytest.raises(PlanError, match="too large for the coarse U sweep on 'kr_class'.*remaster U roughly first"):
        calibrate(virtual_source(0, robot=kr, errors=errors))
