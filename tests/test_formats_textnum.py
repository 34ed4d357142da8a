"""textnum.parse_delimited: the C accelerator and the Python fallback agree, cell by cell."""

import numpy as np
import pytest
from .conftest import corpus_files

from mocapterm import textnum

CASES = [
    (b"1\t2\t3\n4\t\t6\n", "\t", 3),
    (b"1,,3,\n\n4,5\n,,,\n", ",", 3),            # surplus empty cell, short row, empty row
    (b" 1 \t 2\t3\t\t\t\r\n", "\t", 3),           # spaces around cells, CRLF
    (b"1\t2\t3\t4\n", "\t", 3),                   # a non-empty surplus cell: error
    (b"1\tx\t3\n", "\t", 3),                      # not a number
    (b"1\tnan\n", "\t", 2),                       # 'nan' typed in the file is no number
    (b"1,2\n3,1e400\n", ",", 2),                  # huge: inf (the caller rejects it)
    (b"-1.5e-3,+2.,.5\n", ",", 3),
    (b"", "\t", 4),
    (b"1\t2", "\t", 2),                           # no final newline
]


@pytest.mark.parametrize("text,delim,cols", CASES)
def test_c_and_fallback_agree(text, delim, cols):
    if not textnum.ACCELERATED:
        pytest.fail("the C accelerator is not built (a compiler is part of the set-up)")
    a, err_a = textnum.parse_delimited(text, 0, delim, cols, use_c=True)
    b, err_b = textnum.parse_delimited(text, 0, delim, cols, use_c=False)
    assert err_a == err_b
    assert a.shape == b.shape and np.array_equal(a, b, equal_nan=True)


def test_values_and_gaps():
    values, err = textnum.parse_delimited(b"h\n1\t\t3\n4\t5\n", 2, "\t", 3)
    assert err == -1
    assert values[0, 0] == 1 and np.isnan(values[0, 1]) and values[0, 2] == 3
    assert values[1].tolist()[:2] == [4, 5] and np.isnan(values[1, 2])


def test_error_offset_points_at_the_cell():
    text = b"1\t2\n3\tabc\n"
    values, err = textnum.parse_delimited(text, 0, "\t", 2)
    assert text[err:err + 3] == b"abc" and values.shape == (1, 2)


def test_bad_arguments():
    with pytest.raises(ValueError):
        textnum.parse_delimited(b"1", 0, "\n", 1)
    with pytest.raises(ValueError):
        textnum.parse_delimited(b"1", 0, "\t", 0)


@pytest.mark.corpus
@pytest.mark.parametrize("path", corpus_files("trc", "*.trc"), ids=lambda p: p.name)
def test_corpus_tables_agree(path):
    raw = path.read_bytes()
    lines = raw.split(b"\n")
    if len(lines) < 6:
        return
    start = sum(len(ln) + 1 for ln in lines[:5])
    delim = "," if b"," in lines[0] else "\t"
    a = textnum.parse_delimited(raw, start, delim, 320, use_c=True)
    b = textnum.parse_delimited(raw, start, delim, 320, use_c=False)
    assert a[1] == b[1] and np.array_equal(a[0], b[0], equal_nan=True)


FLOAT_CASES = [
    b"1 2 3\n4 5 6\n",
    b"1 2 3\n4 5 6",                                 # last number at the very end
    b"  -0.5\t+2.25e-3\r\n7.\n",
    b"1 2\n3 4 5\n",                                 # ragged
    b"1 2 x3\n",                                     # a bad token inside
    b"1 2\n3 4e",                                    # a bad token at the very end
    b"0.12345678901234567890 1\n2 0.12345678901234567890",   # long mantissas, also last
    b"1e22 1e23 5e-324\n",
    b"",
    b"\n\n  \n",
    b"12345",
]


@pytest.mark.parametrize("text", FLOAT_CASES)
@pytest.mark.parametrize("start", [0, 2])
def test_float_parsers_agree(text, start):
    """parse_floats: the C pass (fast up to the last separator, careful after it) and
    the numpy fallback agree on values, rows, columns and the error offset."""
    if not textnum.ACCELERATED:
        pytest.fail("the C accelerator is not built (a compiler is part of the set-up)")
    a = textnum.parse_floats(text, start, use_c=True)
    b = textnum.parse_floats(text, start, use_c=False)
    assert a[1:] == b[1:] and np.array_equal(a[0], b[0])
