import json
from pathlib import Path

from ballbar_lab.virtual.datasets import build

DATA = Path(__file__).resolve().parents[1] / "data"


def test_committed_data_is_what_the_package_builds(tmp_path):
    """Same files, columns, rows and sidecars; values to one unit in their 12th digit: the CPU's
    sin/cos may differ by an ulp, which moves a value's 12-digit rounding now and then."""
    import numpy as np
    from ballbar_lab.files.run import load_run
    written = build(tmp_path)
    assert len(written) == 9
    for path in written:
        committed = DATA / path.name
        if path.suffix == ".md":
            assert committed.read_text() == path.read_text(), f"data/{path.name} differs: rebuild it"
        elif path.suffix == ".json":
            built, kept = json.loads(path.read_text()), json.loads(committed.read_text())
            for meta in (built, kept):
                meta["data_file"].pop("sha256")   # the CSV's digest: its values are compared below
            assert built == kept, f"data/{path.name} differs: rebuild it"
        else:
            built, kept = load_run(path), load_run(committed)
            assert built.columns == kept.columns and len(built) == len(kept), path.name
            for name in built.columns:
                a, b = built.column(name), kept.column(name)
                np.testing.assert_allclose(a, b, rtol=1e-11, atol=1e-15,
                                           err_msg=f"data/{path.name} {name} differs: rebuild it")


def test_every_data_file_says_it_is_simulated():
    for sidecar in DATA.glob("*.json"):
        meta = json.loads(sidecar.read_text())
        assert meta["simulated"] is True and "truth" in meta, sidecar.name
    assert "simulated" in (DATA / "README.md").read_text()


def test_the_gamma_turn_file_has_its_base_ball_on_the_gamma_axis():
    import numpy as np
    from ballbar_lab.analysis.gamma_turn import gamma_centring
    from ballbar_lab.files.run import load_run
    from ballbar_lab.model.link import LinkSetting
    run = load_run(DATA / "gamma_turn_beta_p90")
    length = run.reading_mm + LinkSetting.from_dict(run.meta["link"]).length_offset_mm
    c = gamma_centring(run.column("q_deg.gamma"), length, float(np.hypot(150.0, 100.0)))
    assert c.offset_magnitude_mm < 0.0005        # as the README says: on the axis (gauge noise 0.25 um)
    assert "physical arm's gamma axis" in (DATA / "README.md").read_text()


def test_the_example_errors_are_not_the_papers_answers():
    from ballbar_lab.virtual.datasets import EXAMPLE_ERRORS
    for joint, paper in (("beta", 0.5043), ("gamma", 0.1626)):
        assert abs(EXAMPLE_ERRORS.datum_deg[joint] - paper) > 0.1
