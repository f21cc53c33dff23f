"""``ballbar-lab design``: the recommended tests of any robot and their predicted standard errors."""

import json

import pytest

from ballbar_lab.cli import main
from ballbar_lab.identification.design import predict_std, recommended_tests
from ballbar_lab.model import catalogue

from test_catalogue import TOML as ROBOT_TOML  # the paper's arm as a user's robot file


def run_json(capsys, *args):
    assert main(["design", *args, "--json"]) == 0
    return json.loads(capsys.readouterr().out)


def assert_matches_library(out, plan, prediction):
    assert [t["label"] for t in out["tests"]] == list(prediction.tests.label)
    for t, test in zip(out["tests"], plan.tests):
        assert t["kind"] == test.kind and t["n_samples"] == test.n_samples
        if test.kind == "circle":
            assert t["joints"] == list(test.joints) and t["radius_mm"] == test.radius_mm
        else:
            assert t["joints"] == [test.joint] and t["range_deg"] == list(test.range_deg)
        assert t["base_ball_mm"] == pytest.approx(test.base_ball_mm, abs=1e-6)
    assert out["std"].keys() == prediction.std.keys()
    for name, std in prediction.std.items():
        assert out["std"][name] == pytest.approx(std, rel=1e-5)
    assert out["unidentifiable"] == prediction.unidentifiable


@pytest.mark.parametrize("name", catalogue.names())
def test_every_catalogue_arm_matches_the_library(name, capsys):
    out = run_json(capsys, "--robot", name, "--samples", "72", "--noise-um", "0.3")
    robot = catalogue.robot(name)
    plan = recommended_tests(robot, n_samples=72, noise_um=0.3)
    assert_matches_library(out, plan, plan.prediction)
    assert out["robot"] == robot.name and out["unidentifiable"] == []
    assert set(out["std"]) == {f"datum_deg.{j}" for j in robot.joint_names}
    # the text form shows every test and every datum with the same rounded numbers
    assert main(["design", "--robot", name, "--samples", "72", "--noise-um", "0.3"]) == 0
    text = capsys.readouterr().out
    for t in out["tests"]:
        assert t["label"] in text
    for name_, std in out["std"].items():
        assert f"{name_}" in text and f"{std:.3g}" in text
    assert "unidentifiable: none" in text


def test_a_robot_file_and_extra_free_parameters(tmp_path, capsys):
    path = tmp_path / "my_arm.toml"
    path.write_text(ROBOT_TOML)
    out = run_json(capsys, "--robot", str(path), "--free", "link_length_mm", "--free", "base_ball_mm.z@0")
    robot = catalogue.load(path)
    plan = recommended_tests(robot)
    free = [*plan.free, "link_length_mm", "base_ball_mm.z@0"]
    assert out["robot"] == "my_arm" and out["free"] == free
    assert_matches_library(out, plan, predict_std(robot, plan.tests, 0.2, free))
    # the paper's arm from its file: the same tests and standard errors as the catalogue's
    paper = run_json(capsys)
    assert [t["length_mm"] for t in paper["tests"]] == pytest.approx([t["length_mm"] for t in out["tests"]])
    assert list(paper["std"].values()) == pytest.approx(list(plan.prediction.std.values()), rel=1e-5)


def test_a_plan_that_leaves_parameters_unidentifiable_says_so(capsys):
    # the flange turn's base ball free on its own absorbs the turn (identification/design.py)
    ball = ["--free", "base_ball_mm.x@5", "--free", "base_ball_mm.y@5", "--free", "base_ball_mm.z@5"]
    out = run_json(capsys, "--robot", "irb140", *ball)
    assert {"datum_deg.6", "base_ball_mm.z@5"} <= set(out["unidentifiable"]) and "not separable" in out["message"]
    assert "datum_deg.6" not in out["std"] and "datum_deg.1" in out["std"]
    assert main(["design", "--robot", "irb140", *ball]) == 0
    text = capsys.readouterr().out
    assert "not identifiable" in text and "unidentifiable: datum_deg." in text


@pytest.mark.parametrize("args, message", [
    (["--robot", "nope"], "ballbar-lab design: unknown robot 'nope': pass one of"),
    (["--free", "datum_deg.Z"], "ballbar-lab design: unknown parameter 'datum_deg.Z'"),
    (["--samples", "4"], "ballbar-lab design: n_samples must be at least 8"),
    (["--noise-um", "-1"], "ballbar-lab design: noise_um and resolution_um must be finite"),
])
def test_bad_input_is_one_line_and_exit_2(args, message, capsys):
    assert main(["design", *args]) == 2
    err = capsys.readouterr().err
    assert err.startswith(message) and err.count("\n") == 1


def test_help_names_the_options_and_defaults(capsys):
    with pytest.raises(SystemExit) as stop:
        main(["design", "--help"])
    assert stop.value.code == 0
    out = " ".join(capsys.readouterr().out.split())
    for text in ("--robot ROBOT", "irb140", "robot file", "--samples", "(default: 360)", "--noise-um",
                 "(default: 0.2)", "--free NAME", "--json", "standard error"):
        assert text in out
    with pytest.raises(SystemExit):
        main(["--help"])
    assert "design" in capsys.readouterr().out
