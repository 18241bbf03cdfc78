"""CSV / JSON / C-header views of one switching table, and ``qcontrol export``."""

from __future__ import annotations

import csv
import io
import json
import shutil
import subprocess

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from test_export_timelines import designed_timeline, pursuit_timeline, saccade_timeline, timelines

import qcontrol as qc
from qcontrol.cli import main
from qcontrol.export import (
    build_table,
    dumps,
    from_c_header,
    from_csv,
    from_json,
    loads,
    parse_tick,
    quantization_report,
    quantize_timeline,
    read_table,
    to_csv,
    to_json,
    write_table,
)

FORMATS = ("csv", "json", "c")


@settings(max_examples=40, deadline=None)
@given(timelines(), st.sampled_from(FORMATS), st.sampled_from(["fixed", "fifo", "least_used"]),
       st.sampled_from(["10us", "2.5us", "1ms"]))
def test_every_format_round_trips_the_table_and_the_quantized_timeline(tl, fmt, policy, tick):
    table = build_table(tl, tick_s=tick, policy=policy, min_interval_s=0)
    back = loads(dumps(table, fmt))
    assert back == table
    assert back.to_timeline() == quantize_timeline(tl, parse_tick(tick))


def test_csv_layout_metadata_then_header_then_rows():
    table = build_table(saccade_timeline())
    lines = to_csv(table).splitlines()
    meta = [line for line in lines if line.startswith("#")]
    assert lines[: len(meta)] == meta, "metadata comes first"
    keys = [line[2:].split(":")[0] for line in meta]
    assert {"format", "tick_s", "plant", "source_sha256"} <= set(keys)
    rows = list(csv.reader(io.StringIO("\n".join(lines[len(meta):]))))
    assert rows[0] == ["tick", "time_s", "actuator", "unit", "state", "level"]
    assert len(rows) - 1 == table.n_rows == 8
    for tick, time_s, *_ in rows[1:]:
        assert float(time_s) == pytest.approx(int(tick) * 1e-5, abs=1e-15)
    assert [int(r[5]) for r in rows[1:]] == [1, 2, 3, 2, 1, 2, 3, 4]


def test_formats_refuse_other_major_versions_and_unknown_keys():
    table = build_table(qc.Timeline(times=[0.0], deltas=[1]))
    text = to_csv(table)
    with pytest.raises(ValueError, match="major version 2 is not supported"):
        from_csv(text.replace("switching_table/1", "switching_table/2"))
    data = json.loads(dumps(table, "json"))
    data["colour"] = "red"
    with pytest.raises(ValueError, match="unknown metadata key.*colour"):
        from_json(json.dumps(data))
    data["format"] = "qcontrol.switching_table/1.3"  # a newer minor version may add keys
    assert from_json(json.dumps(data)) == table
    with pytest.raises(ValueError, match="is not a switching table"):
        from_json(json.dumps({"format": "qcontrol.timeline/1", "rows": []}))
    header = dumps(table, "c").replace("switching_table/1", "switching_table/7")
    with pytest.raises(ValueError, match="major version 7"):
        from_c_header(header)


def test_readers_detect_edits_and_corruption():
    table = build_table(saccade_timeline(), tick_s="10us")
    text = to_csv(table)
    last = text.rstrip().splitlines()[-1]
    tick, time_s, *rest = last.split(",")
    moved = text.replace(last, ",".join([str(int(tick) + 1), repr((int(tick) + 1) * 1e-5), *rest]))
    with pytest.raises(ValueError, match="CRC-32 mismatch"):
        from_csv(moved)
    with pytest.raises(ValueError, match="disagrees with tick"):
        from_csv(text.replace(last, ",".join([tick, "0.5", *rest])))
    with pytest.raises(ValueError, match="n_rows=8 but the file has 7"):
        from_csv(text.replace(last + "\n", ""))
    with pytest.raises(ValueError, match="header"):
        from_csv(text.replace("tick,time_s,actuator", "tick,time,actuator"))
    with pytest.raises(ValueError, match=r"row 7 .*level column says 5"):
        from_json(dumps(table, "json").replace("[2883, 0.02883, 0, 4, 1, 4]", "[2883, 0.02883, 0, 4, 1, 5]"))
    with pytest.raises(ValueError, match="not valid JSON"):
        from_json("{")


def test_write_and_read_files_by_suffix(tmp_path):
    table = build_table(pursuit_timeline(), policy="fifo")
    for name in ("p.csv", "p.json", "p.h"):
        assert read_table(write_table(table, tmp_path / name)) == table
    with pytest.raises(ValueError, match="cannot tell the format"):
        write_table(table, tmp_path / "p.bin")
    with pytest.raises(ValueError, match="format='xml' must be one of"):
        dumps(table, "xml")


def test_c_identifier_is_checked():
    with pytest.raises(ValueError, match="name='1abc' must be a C identifier"):
        dumps_c = __import__("qcontrol.export.formats", fromlist=["to_c_header"]).to_c_header
        dumps_c(build_table(qc.Timeline(times=[0.0], deltas=[1])), name="1abc")


@pytest.mark.skipif(shutil.which("gcc") is None, reason="needs a C compiler (gcc) to compile the header")
def test_c_header_compiles_and_its_rows_equal_the_csv(tmp_path):
    table = build_table(saccade_timeline().then(
        qc.Timeline(times=[0.2, 0.21], deltas=[-6, 2], initial_level=4, min_level=-16), at=0.0),
        tick_s="2.5us", policy="fifo", plant=qc.Plant.thesis(pair=True))
    (tmp_path / "move.h").write_text(dumps(table, "c"))
    (tmp_path / "main.c").write_text(
        '#include <stdio.h>\n#include "move.h"\n'
        "int main(void) {\n"
        '  printf("%u %u %u %d\\n", (unsigned)QC_TABLE_N_ROWS, (unsigned)QC_TABLE_TICK_NS,\n'
        "         (unsigned)QC_TABLE_CRC32, QC_TABLE_FINAL_LEVEL);\n"
        "  for (unsigned i = 0; i < QC_TABLE_N_ROWS; ++i)\n"
        '    printf("%u,%u,%u,%u,%d\\n", (unsigned)qc_table[i].tick, qc_table[i].actuator,\n'
        "           qc_table[i].unit, qc_table[i].state, qc_table[i].level);\n"
        "  return 0;\n}\n")
    subprocess.run(["gcc", "-std=c99", "-Wall", "-Werror", "-o", str(tmp_path / "dump"),
                    str(tmp_path / "main.c")], check=True, capture_output=True, timeout=60)
    out = subprocess.run([str(tmp_path / "dump")], check=True, capture_output=True, text=True,
                         timeout=30).stdout.splitlines()
    assert out[0].split() == [str(table.n_rows), "2500", str(table.checksum()), str(table.final_level)]
    expected = [f"{t},{a},{u},{s},{lv}" for t, _, a, u, s, lv in table.rows()]
    assert out[1:] == expected


# ---------------------------------------------------------------------- CLI
@pytest.mark.parametrize("fmt", FORMATS)
@pytest.mark.parametrize("make", [saccade_timeline, pursuit_timeline], ids=["saccade", "pursuit"])
def test_cli_export_writes_every_format(tmp_path, capsys, fmt, make):
    tl = make()
    source = tmp_path / "tl.json"
    source.write_text(tl.to_json())
    out = tmp_path / f"table.{ {'csv': 'csv', 'json': 'json', 'c': 'h'}[fmt] }"
    assert main(["export", str(source), "--format", fmt, "--tick", "10us", "-o", str(out),
                 "--policy", "fifo"]) == 0
    printed = capsys.readouterr().out
    assert "residual vibration" in printed and f"wrote {out}" in printed
    table = read_table(out)
    assert table.to_timeline() == quantize_timeline(tl, 1e-5)
    assert table.source_sha256 and table.policy == "fifo"


def test_cli_export_to_stdout_and_errors(tmp_path, capsys):
    source = tmp_path / "tl.json"
    source.write_text(qc.Timeline(times=[0.0, 0.0004], deltas=[1, 1]).to_json())
    assert main(["export", str(source), "--tick", "1us"]) == 0
    captured = capsys.readouterr()
    assert from_csv(captured.out).n_rows == 2
    assert "thesis 2nd-order default" in captured.err
    assert main(["export", str(source), "--tick", "1ms"]) == 2
    assert "qcontrol: error: tick collision: events 0" in capsys.readouterr().err
    assert main(["export", str(source), "--tick", "fast"]) == 2
    assert "qcontrol: error: --tick='fast' must be a duration" in capsys.readouterr().err
    assert main(["export", str(source), "--min-interval", "0x"]) == 2
    assert "qcontrol: error: --min-interval='0x' must be a duration" in capsys.readouterr().err
    assert main(["export", str(source), "--min-interval", "0ms", "--tick", "1us"]) == 0  # 0ms disables it
    capsys.readouterr()
    assert main(["export", str(source), "--name", "move"]) == 2
    assert "--name='move' applies to the C header format only" in capsys.readouterr().err
    (tmp_path / "bad.json").write_text("{}")
    assert main(["export", str(tmp_path / "bad.json")]) == 2
    assert "missing 'format'" in capsys.readouterr().err


def test_cli_export_reports_the_interval_rule(tmp_path, capsys):
    source = tmp_path / "tl.json"
    source.write_text(qc.Timeline(times=[0.0, 1e-3, 1.5e-3], deltas=[1, 1, -1]).to_json())
    assert main(["export", str(source)]) == 2
    assert "below the minimum switching interval 0.9 ms" in capsys.readouterr().err
    assert main(["export", str(source), "--policy", "fifo", "--usage", "-o", str(tmp_path / "t.csv")]) == 0
    assert "actuator 0 switches: 1:2 2:1" in capsys.readouterr().out
    assert main(["export", str(source), "--min-interval", "0", "-o", str(tmp_path / "t.csv")]) == 0
    assert np.array_equal(read_table(tmp_path / "t.csv").unit, [1, 2, 2])


@pytest.mark.parametrize("kind", ["saccade", "pursuit"])
def test_designed_commands_export_in_every_format_at_a_cost_far_below_a_percent(tmp_path, capsys, kind):
    tl = designed_timeline(kind)
    plant = qc.Plant.thesis() if kind == "saccade" else qc.Plant.thesis(order=3)
    report = quantization_report(tl, "10us", plant=plant)
    assert report.residual_difference < 1e-3  # levels: far below 1 % of a level
    assert report.residual_quantized < report.residual_exact + 1e-3
    source = tmp_path / "tl.json"
    source.write_text(tl.to_json())
    for fmt, suffix in (("csv", "csv"), ("json", "json"), ("c", "h")):
        out = tmp_path / f"t.{suffix}"
        # the fixed order cannot meet the 0.9 ms unit interval on the designed pursuit; fifo can
        assert main(["export", str(source), "--format", fmt, "--policy", "fifo", "-o", str(out)]) == 0
        assert read_table(out).to_timeline() == quantize_timeline(tl, 1e-5)
    assert "residual vibration" in capsys.readouterr().out


@pytest.mark.skipif(shutil.which("gcc") is None, reason="needs a C compiler (gcc) to compile the headers")
def test_two_exported_headers_are_named_after_their_files_and_work_together(tmp_path, capsys):
    sources = {"saccade-0to4": saccade_timeline(), "pursuit": pursuit_timeline()}
    tables = {}
    for stem, tl in sources.items():
        (tmp_path / f"{stem}.json").write_text(tl.to_json())
        assert main(["export", str(tmp_path / f"{stem}.json"), "--policy", "fifo", "-o",
                     str(tmp_path / f"{stem}.h")]) == 0
        tables[stem] = read_table(tmp_path / f"{stem}.h")
    text = (tmp_path / "saccade-0to4.h").read_text()
    assert "#ifndef SACCADE_0TO4_H" in text and "static const saccade_0to4_row_t saccade_0to4[" in text
    assert main(["export", str(tmp_path / "pursuit.json"), "--policy", "fifo", "--name", "ramp", "-o",
                 str(tmp_path / "other.h")]) == 0
    assert "#define RAMP_N_ROWS 39u" in (tmp_path / "other.h").read_text()
    (tmp_path / "main.c").write_text(
        '#include <stdio.h>\n#include "saccade-0to4.h"\n#include "pursuit.h"\n'
        "int main(void) {\n"
        '  printf("%u %u\\n", (unsigned)SACCADE_0TO4_N_ROWS, (unsigned)PURSUIT_N_ROWS);\n'
        '  printf("%u %u\\n", (unsigned)saccade_0to4[7].tick, (unsigned)pursuit[38].tick);\n'
        "  return 0;\n}\n")
    subprocess.run(["gcc", "-std=c99", "-Wall", "-Werror", "-o", str(tmp_path / "both"),
                    str(tmp_path / "main.c")], check=True, capture_output=True, timeout=60)
    out = subprocess.run([str(tmp_path / "both")], check=True, capture_output=True, text=True,
                         timeout=30).stdout
    sac, pur = tables["saccade-0to4"], tables["pursuit"]
    assert out.split() == [str(sac.n_rows), str(pur.n_rows), str(sac.tick[7]), str(pur.tick[38])]
    capsys.readouterr()


def test_written_times_are_clean_decimals_and_still_round_trip(tmp_path):
    tl = qc.Timeline(times=[0.0, 0.02089, 0.025290000000000003], deltas=[1, 1, -1])
    table = build_table(tl)
    for fmt in FORMATS:
        text = dumps(table, fmt)
        assert "0.020890000000000002" not in text and "0.025290000000000003" not in text
        assert loads(text) == table
    assert to_csv(table).splitlines()[-2:] == ["2089,0.02089,0,2,1,2", "2529,0.02529,0,2,0,1"]


def test_json_is_one_key_and_one_row_per_line_and_strict():
    table = build_table(pursuit_timeline(), policy="fifo")
    text = dumps(table, "json")
    lines = text.splitlines()
    assert lines[0] == "{" and lines[-1] == "}" and lines[1].startswith(' "format": ')
    rows = [line for line in lines if line.startswith("  [")]
    assert len(rows) == table.n_rows and json.loads(rows[0].rstrip(",")) == list(table.rows()[0])
    assert json.loads(text, parse_constant=lambda c: pytest.fail(c)) == json.loads(to_json(table, indent=None))
    empty = build_table(qc.Timeline(times=[], deltas=[]))
    assert json.loads(dumps(empty, "json"))["rows"] == []


def test_export_without_a_plant_keeps_the_timelines_bounds(tmp_path, capsys):
    source = tmp_path / "tl.json"
    source.write_text(qc.Timeline(times=[0.0, 0.01], deltas=[-3, 1], min_level=-16).to_json())
    assert main(["export", str(source), "-o", str(tmp_path / "t.csv")]) == 0
    out = capsys.readouterr().out
    assert "thesis 2nd-order default (the timeline carries none)" in out  # the report says which model it used
    assert read_table(tmp_path / "t.csv").level.tolist() == [-1, -2, -3, -2]
