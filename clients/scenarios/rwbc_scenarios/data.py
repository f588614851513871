"""Reading what a scenario recorded: rwbc-record's CSV files, rwbc-echo's JSON lines and the
runner's own JSON files."""

import csv
import json
import math
import os


def read_csv(path):
    """Returns {column: [value]} (empty if the file is missing or has no rows): ints for the
    integers rwbc-record writes exactly (stamps, sequence numbers, steps, goal ids), else floats
    (nan for what does not parse)."""
    if not os.path.exists(path):
        return {}
    with open(path, newline="") as f:
        reader = csv.reader(f)
        header = next(reader, None)
        if header is None:
            return {}
        cols = {h: [] for h in header}
        for row in reader:
            if len(row) != len(header):
                continue
            for h, v in zip(header, row):
                try:
                    cols[h].append(int(v) if v.isdigit() else float(v))
                except ValueError:
                    cols[h].append(math.nan)
    return cols


def read_json_lines(path):
    """The JSON objects of a file with one a line (rwbc-echo's output); other lines are skipped."""
    out = []
    try:
        with open(path, errors="replace") as f:
            for line in f:
                if line.startswith("{"):
                    try:
                        out.append(json.loads(line))
                    except ValueError:
                        pass  # the last line of a stopped rwbc-echo may be cut
    except OSError:
        pass
    return out


def read_json(path, default):
    try:
        with open(path) as f:
            return json.load(f)
    except (OSError, ValueError):
        return default


def percentile(values, p):
    v = sorted(x for x in values if not math.isnan(x))
    if not v:
        return math.nan
    return v[min(len(v) - 1, int(p * (len(v) - 1) + 0.5))]


def recorded(out_dir):
    """state, diagnostics and ground truth of a scenario folder, as read_csv columns."""
    return (read_csv(os.path.join(out_dir, "state.csv")),
            read_csv(os.path.join(out_dir, "diagnostics.csv")),
            read_csv(os.path.join(out_dir, "ground_truth.csv")))


def yaw(qx, qy, qz, qw):
    return math.atan2(2.0 * (qw * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz))


def unwrap(angles):
    out, offset, previous = [], 0.0, None
    for a in angles:
        if previous is not None:
            d = a - previous
            if d > math.pi:
                offset -= 2 * math.pi
            elif d < -math.pi:
                offset += 2 * math.pi
        previous = a
        out.append(a + offset)
    return out
