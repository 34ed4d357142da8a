"""The README's and the docs' examples run as written: the sample plan exists and stitches,
the convert comment names only formats that write, the TUI's parameter example is taken."""

from __future__ import annotations

import re
from pathlib import Path

from click.testing import CliRunner

from mocapterm.cli import cli
from mocapterm.io import formats

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text()


def test_every_sample_data_path_in_the_readme_exists():
    named = set(re.findall(r"sample_data/[\w./-]+", README))
    assert "sample_data/piece.toml" in named
    for rel in named:
        assert (ROOT / rel.rstrip(".")).exists(), rel


def test_the_readme_choreo_example_runs(tmp_path):
    line = next(line for line in README.splitlines() if "mocapterm choreo" in line)
    assert "sample_data/piece.toml" in line
    res = CliRunner().invoke(cli, ["choreo", str(ROOT / "sample_data" / "piece.toml"), "-o",
                                   str(tmp_path / "piece.bvh"), "--report", str(tmp_path / "piece.json")])
    assert res.exit_code == 0, res.output
    assert (tmp_path / "piece.bvh").is_file() and (tmp_path / "piece.json").is_file()


def test_the_readme_convert_comment_lists_only_writers_and_names_to():
    line = next(line for line in README.splitlines() if "mocapterm convert" in line and "# writes" in line)
    listed = {name.strip().lower().replace(" ", "-") for name in line.split("# writes", 1)[1].split(",")}
    writers = {f.name for f in formats() if f.can_write}
    assert listed <= writers | {"gltf"}, listed - writers
    assert not listed & {f.name for f in formats() if not f.can_write}     # ase, amc, asf: no writer
    assert "--to" in README


def test_the_tui_parameter_example_is_accepted():
    from mocapterm.codecs import get_codec
    from mocapterm.codecs.params import parse_params, split_items
    text = (ROOT / "docs" / "tui.md").read_text()
    example = re.search(r"e\.g\. `(\w+=[\d.]+)`", text).group(1)
    got = parse_params(split_items(example), ["vbr"], where="parameter")
    key, value = example.split("=")
    assert got == {"vbr": {key: value}}
    get_codec("vbr").resolve(got["vbr"])       # in the codec's range


def test_the_acl_sjson_row_of_formats_is_complete():
    row = next(line for line in (ROOT / "docs" / "formats.md").read_text().splitlines()
               if line.startswith("| ACL SJSON"))
    cells = [c.strip() for c in row.strip("|").split("|")]
    assert len(cells) == 7 and all(cells) and "branch" not in row
