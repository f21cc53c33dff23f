"""The numpy reader of a Run CSV: what it takes (the rules of the earlier pandas reader), what it
refuses and how the refusal names the file, line and column; the C-parser path and the exact
line-by-line reader agree."""

import hashlib

import numpy as np
import pytest

from ballbar_lab.errors import RunFileError
from ballbar_lab.files.csvread import read_csv, read_rows

H = b"a,b\n"


def both(tmp_path, data: bytes, recording: bool = False):
    """read_csv, and read_rows on the same bytes (the exact reader on its own)."""
    path = tmp_path / "r.csv"
    path.write_bytes(data)
    columns, digest, dropped = read_csv(path, recording)
    limit = len(data) - (len(data) - data.rfind(b"\n") - 1 if dropped else 0)
    with open(path, "rb") as fh:
        exact = read_rows(path, fh, limit, list(columns))
    return columns, digest, dropped, exact


LOADS = [
    (H + b"1,2\n3,4\n", [1, 3], [2, 4]),
    (b"a,b\r\n1,2\r\n3,4\r\n", [1, 3], [2, 4]),  # Windows line ends
    (H + b"1,2\r3,4\r\n", [1, 3], [2, 4]),  # old Mac line ends
    (H + b"1,2\n\n  \n\t\n3,4\n\n", [1, 3], [2, 4]),  # blank lines are skipped
    (H + b" 1 ,\t2 \n", [1], [2]),  # blanks around a number
    (H + b'"1"," 2"\n', [1], [2]),  # quoted numbers
    (H + b"1,2,\n3,4,\n", [1, 3], [2, 4]),  # a trailing comma
    (H + b"1e3,+2\n.5,5.\n1E-3,-0\n", [1000, 0.5, 0.001], [2, 5, -0.0]),
    (H + b"1,2\n3,4", [1, 3], [2, 4]),  # a complete unterminated last row is kept
    (H + b"1,2\n3,", [1], [2]),  # an incomplete one is dropped
    (H + b"007,18446744073709551615\n", [7], [18446744073709551615.0]),
    (H + b"1,inf\n", [1], [np.inf]),  # read; the Run refuses it (NaN or inf at row ...)
]


# a recording drops an unterminated last line whatever it holds (tested below)
@pytest.mark.parametrize("data, a, b, recording", [(*case, False) for case in LOADS]
                         + [(*case, True) for case in LOADS if case[0].endswith(b"\n")])
def test_what_loads(tmp_path, data, a, b, recording):
    columns, digest, dropped, exact = both(tmp_path, data, recording)
    assert list(columns) == ["a", "b"]
    assert columns["a"].tolist() == a and columns["b"].tolist() == b
    assert all(np.array_equal(columns[k], exact[k]) for k in columns)
    used = data if not dropped else data[:data.rfind(b"\n") + 1]
    assert digest == hashlib.sha256(used).hexdigest()


def test_a_recording_drops_its_unterminated_last_row(tmp_path):
    columns, digest, dropped, _ = both(tmp_path, H + b"1,2\n3,4", recording=True)
    assert dropped and columns["a"].tolist() == [1.0]
    assert digest == hashlib.sha256(H + b"1,2\n").hexdigest()


def test_header_only_gives_empty_columns(tmp_path):
    columns, _, dropped, _ = both(tmp_path, H + b"\n")
    assert not dropped and [len(v) for v in columns.values()] == [0, 0]


@pytest.mark.parametrize("data, message", [
    (H + b"1,2\n3,abc\n", r"r.csv: column 'b' is not numeric \(line 3, data line 2: 'abc'\)"),
    (H + b"1,2\n\n3\n", r"r.csv, line 4: data line 2 has no number in column 'b'"),
    (H + b"1,\n", r"line 2: data line 1 has no number in column 'b'"),
    (H + b"NA,1\n", r"line 2: data line 1 has no number in column 'a'"),
    (H + b"nan,1\n", r"line 2: data line 1 has no number in column 'a'"),
    (H + b"1,2\n3,4,5\n", r"not a valid CSV table: line 3 \(data line 2\) has 3 fields"),
    (H + b"1,2,3\n", r"not a valid CSV table: line 2 \(data line 1\) has 3 fields"),
    (H + b'"1,2\n', r"line 2 has a misplaced or unclosed quote"),
    (H + b"1,2\n\xff,3\n", r"not UTF-8 text: line 3 has the byte 0xff"),
    (H + "1\u00a0,2\n".encode(), r"column 'a' is not numeric"),  # a no-break space
    (H + "\u0661,2\n".encode(), r"column 'a' is not numeric"),  # an Arabic-Indic digit
    (H + b"0x10,1\n", r"column 'a' is not numeric"),
    (H + b"1_0,1\n", r"column 'a' is not numeric"),
    (H + b"1d3,1\n", r"column 'a' is not numeric"),
    (H + b"True,1\n", r"column 'a' is not numeric"),
    (H + b"1,2\n#c\n", r"column 'a' is not numeric \(line 3"),
    (H + b"1,2\x00\n", r"column 'b' is not numeric"),
    (b"a,b,\n1,2,\n", r"header \['a', 'b', ''\] does not parse"),
    (b'"a",b\n1,2\n', r"does not parse as column names"),
    (b"\xef\xbb\xbfa,b\n1,2\n", r"does not parse as column names"),
    (b"a,b\r1,2\r", r"no complete header line"),
    (b"", r"empty"),
])
@pytest.mark.parametrize("recording", [False, True])  # read by path / as the bytes are hashed
def test_what_is_refused_names_line_and_column(tmp_path, data, message, recording):
    path = tmp_path / "r.csv"
    path.write_bytes(data)
    with pytest.raises(RunFileError, match=message):
        read_csv(path, recording)


def test_the_parser_and_the_exact_reader_agree_on_a_long_file(tmp_path):
    rng = np.random.default_rng(3)
    values = rng.normal(0.0, 1e3, (5000, 3)) * 10.0 ** rng.integers(-8, 8, (5000, 3))
    lines = [",".join("%.12g" % v for v in row) for row in values]
    data = ("x,y,z\r\n" + "\r\n".join(lines) + "\r\n").encode()
    columns, digest, dropped, exact = both(tmp_path, data)
    assert not dropped and digest == hashlib.sha256(data).hexdigest()
    want = np.array([[float("%.12g" % v) for v in row] for row in values])
    for j, name in enumerate("xyz"):
        assert np.array_equal(columns[name], want[:, j]) and np.array_equal(exact[name], want[:, j])


def test_a_well_formed_file_takes_the_c_parser_alone(tmp_path, monkeypatch):
    import ballbar_lab.files.csvread as csvread

    def refuse(*args):
        raise AssertionError("the line-by-line reader was used")
    monkeypatch.setattr(csvread, "read_rows", refuse)
    path = tmp_path / "r.csv"
    path.write_bytes(b"time_s,reading_mm\r\n0,1.5\r\n\r\n0.001,-2e-05\r\n")
    columns, _, _ = read_csv(path, False)
    assert columns["reading_mm"].tolist() == [1.5, -2e-05]
    path.write_bytes(H + b"1,nan\n")  # a NaN needs the exact reader's message
    with pytest.raises(AssertionError, match="line-by-line"):
        read_csv(path, False)


def test_a_file_replaced_while_it_is_read_gives_the_bytes_hashed(tmp_path, monkeypatch):
    import ballbar_lab.files.csvread as csvread
    path = tmp_path / "r.csv"
    first = H + b"1,2\n"
    path.write_bytes(first)
    real = csvread._parse

    def replace_then_parse(source, header, skiprows):
        if isinstance(source, type(path)):  # numpy opens the path: another file is there now
            (tmp_path / "new.csv").write_bytes(H + b"7,8\n9,10\n")
            (tmp_path / "new.csv").replace(path)
        return real(source, header, skiprows)
    monkeypatch.setattr(csvread, "_parse", replace_then_parse)
    columns, digest, _ = read_csv(path, False)
    assert columns["a"].tolist() == [1.0] and digest == hashlib.sha256(first).hexdigest()
