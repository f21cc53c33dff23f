"""Joint roles on every catalogue arm: the procedures and the one-shot identification run on each."""

import ast
import pathlib

import numpy as np
import pytest

import ballbar_lab
from ballbar_lab.calibration import one_shot_identification
from ballbar_lab.errors import InputError, PlanError
from ballbar_lab.identification.design import recommended_tests
from ballbar_lab.model import catalogue
from ballbar_lab.model.errormodel import ErrorModel
from ballbar_lab.model.roles import JointRoles
from ballbar_lab.model.urdf import from_urdf
from ballbar_lab.procedures import virtual_source
from ballbar_lab.procedures.trammel import plan_link, trammel_setup
from ballbar_lab.procedures.wrist import beta_trammel_procedure
from ballbar_lab.programs.builders import joint_move_program
from urdf_tools import urdf_of

PAPER_NAMES = {"theta", "W", "U", "gamma", "beta", "alpha"}
ROOT = pathlib.Path(ballbar_lab.__file__).parent
#: Files that may name the paper's joints: the paper's arm's own definition (its catalogue entry) and
#: the FANUC listing writer's axis map (programs/writers.py, which reads the robot's controller dict).
ALLOWED = {"model/catalogue/fanuc_like.py", "programs/writers.py",
           "files/columns.py"}  # "theta" there is a column header meaning an angle, not a joint


def _urdf_robot():
    arm = catalogue.robot("irb140")
    return from_urdf(urdf_of(arm), tool_mm=(0.0, 100.0, 150.0), roles=arm.roles, name="irb140 (URDF)")


ROBOTS = [catalogue.robot(n) for n in catalogue.names()] + [_urdf_robot()]


def test_no_paper_joint_names_in_the_package():
    found, searched = [], 0
    for f in sorted(ROOT.rglob("*.py")):
        if f.relative_to(ROOT).as_posix() in ALLOWED:
            continue
        searched += 1
        for node in ast.walk(ast.parse(f.read_text())):
            if isinstance(node, ast.Constant) and node.value in PAPER_NAMES:
                found.append(f"{f.relative_to(ROOT)}:{node.lineno} {node.value!r}")
    assert searched > 60 and found == []


def test_the_search_can_find_a_name(tmp_path):
    tree = ast.parse('x = {"beta": 1}')
    assert any(isinstance(n, ast.Constant) and n.value in PAPER_NAMES for n in ast.walk(tree))


def test_paper_arm_roles_limits_speeds_controller():
    arm = catalogue.robot("fanuc_like")
    assert arm.roles.circle_joints == ("W", "U") and arm.role("wrist_roll") == "gamma"
    assert arm.limits_deg[4] == (-140.0, 140.0) and arm.speeds_deg_s[5] == 400.0
    assert arm.controller["coupling"] == [[2, 1, -1.0]]
    text = str(arm)
    assert "limits_deg" in text and "wrist_bend" in text and "-140..140" in text


def test_role_errors_name_the_role():
    arm = catalogue.robot("ur5")
    bare = type(arm)(arm.joint_names, arm.a_mm, arm.alpha_deg, arm.d_mm, arm.offset_deg)
    with pytest.raises(InputError, match="no wrist_bend joint"):
        bare.role("wrist_bend")
    with pytest.raises(InputError, match="not a joint"):
        JointRoles(base="nope").check(arm.joint_names)
    with pytest.raises(InputError, match="two roles"):
        JointRoles(base="J1", elbow="J1")


@pytest.mark.parametrize("arm", ROBOTS, ids=lambda r: r.name)
def test_catalogue_arm_points_the_tool_down_and_has_a_full_plan(arm):
    from ballbar_lab.model.wrist_geometry import teach_pose_deg

    assert arm.frames(teach_pose_deg(arm))[0, -1, 2, 2] == pytest.approx(-1.0, abs=1e-9)
    plan = recommended_tests(arm, n_samples=90)
    assert plan.prediction.unidentifiable == []
    assert max(plan.prediction.tests.span_mm) < 12.0


@pytest.mark.parametrize("arm", ROBOTS, ids=lambda r: r.name)
def test_one_shot_recovers_every_datum_over_ten_seeds(arm):
    for seed in range(10):
        rng = np.random.default_rng(100 + seed)
        given = {j: float(rng.uniform(-0.1, 0.1)) for j in arm.joint_names}
        fit, _ = one_shot_identification(virtual_source(seed, ErrorModel(datum_deg=given), robot=arm), n_samples=180)
        for j in arm.joint_names:
            err = fit.values[f"datum_deg.{j}"] - given[j]
            assert abs(err) < 0.002, (seed, j, err)
            assert abs(err) < 3.0 * fit.std[f"datum_deg.{j}"], (seed, j, err, fit.std[f"datum_deg.{j}"])


@pytest.mark.parametrize("arm", ROBOTS[:4], ids=lambda r: r.name)
def test_beta_trammel_finds_the_bend_datum_over_ten_seeds(arm):
    setup = trammel_setup(arm)
    bend = arm.role("wrist_bend")
    for seed in range(10):
        datum = float(np.random.default_rng(200 + seed).uniform(-0.3, 0.3))
        src = virtual_source(seed, ErrorModel(datum_deg={bend: datum}), setup.base_ball_mm, robot=arm)
        r = beta_trammel_procedure(src, setup, plan_link(setup.link_length_mm - 3, setup.link_length_mm + 3).link,
                                   offset=0.0, remaster=False, n_samples=720)
        assert r.datum_error_deg == pytest.approx(datum, abs=0.001), seed
        assert r.remastering_deg == {bend: pytest.approx(-r.datum_error_deg)}


@pytest.mark.parametrize("arm", ROBOTS[:4], ids=lambda r: r.name)
def test_flange_datum_enters_the_trammel_as_the_model_says(arm):
    setup = trammel_setup(arm)
    flange = arm.role("flange")
    src = virtual_source(4, ErrorModel(datum_deg={flange: 0.2}), setup.base_ball_mm, robot=arm)
    r = beta_trammel_procedure(src, setup, plan_link(setup.link_length_mm - 3, setup.link_length_mm + 3).link,
                               offset=0.0, remaster=False, n_samples=720)
    # the sign per wrist: paper's arm -t/t' (docs/method.md, "Trammel"), the others from their geometry
    assert r.datum_error_deg == pytest.approx(setup.flange_per_deg * 0.2, abs=0.001)


def test_paper_arm_flange_sign_is_minus_t_over_t_prime():
    setup = trammel_setup(catalogue.robot("fanuc_like"))
    assert setup.flange_per_deg == pytest.approx(-100.0 / 150.0)
    assert setup.sign == 1.0


def test_programs_are_refused_outside_that_robots_limits():
    irb = catalogue.robot("irb140")
    with pytest.raises(PlanError, match="outside the joint limits -120..120 deg of 'irb140'"):
        joint_move_program(irb, [0, -60, -30, 0, 90, 0], "5", [90, 170], 5.0)
    ur5 = catalogue.robot("ur5")  # the same angle is fine on an arm whose joint turns ±360°
    assert joint_move_program(ur5, [0, -70, 70, 90, 90, 0], "wrist2", [90, 170], 5.0).n_points == 2


@pytest.mark.parametrize("name", ["irb140", "ur5", "kr_class"])
def test_u_zero_sweep_finds_the_elbow_datum(name):
    from ballbar_lab.procedures.contouring import find_u_zero

    arm = catalogue.robot(name)
    src = virtual_source(0, ErrorModel(datum_deg={arm.role("elbow"): -0.12}), robot=arm)
    # the coarse sweep sizes itself: irb140's and the KR's circles would leave the sync window at ±0.5°
    r = find_u_zero(src, n_samples=1200, compensate_gear=False)
    assert (r.coarse.offsets_deg[-1] == 0.5) == (name == "ur5")
    assert r.datum_error_deg == pytest.approx(-0.12, abs=0.002)
