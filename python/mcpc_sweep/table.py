"""The results table: one CSV row per run with every parameter and metric. Floats are written
with repr (they read back bitwise), booleans as 1 / 0, NaN as nan; a missing metric (a run that
crashed) is empty. Rows are appended and flushed as runs finish, so an interrupted sweep keeps
what it finished; a torn last line is dropped when read."""
import csv
import io
import math
import os


def _cell(v):
    if v is None:
        return ""
    if isinstance(v, bool):
        return "1" if v else "0"
    if isinstance(v, float):
        return repr(v)
    if isinstance(v, (list, tuple)):
        return " ".join(_cell(x) for x in v)
    return str(v)


def row_of(rec, columns):
    """The CSV cells of a run record (engine.run_isolated) for the table's columns."""
    values = {"run": rec["run"], "key": rec["key"], "robot": rec["robot"],
              "motion": rec["motion"], "status": rec["status"], "error": rec["error"],
              "run_s": rec["run_s"], "wall_s": rec["wall_s"]}
    values.update(rec["params"])
    values.update(rec["metrics"])
    return [_cell(values.get(c)).replace("\r", " ").replace("\n", " ") for c in columns]


def read_rows(path, columns=None):
    """The table's rows as dicts of strings (the torn last line of an interrupted write is
    dropped). With columns: raises ValueError if the header differs (another spec's table)."""
    if not os.path.exists(path):
        return []
    with open(path, newline="") as f:
        text = f.read()
    if not text.endswith("\n"):  # a torn last line (cells are one line each, see row_of)
        text = text[:text.rfind("\n") + 1]
    reader = csv.reader(io.StringIO(text))
    header = next(reader, None)
    if header is None:
        return []
    if columns is not None and header != list(columns):
        raise ValueError(f"{path}: its columns are not this spec's ({', '.join(header)})")
    return [dict(zip(header, r)) for r in reader if len(r) == len(header)]


class Writer:
    """Appends rows to the table, writing the header to a new (or empty) file; a torn last
    line left by an interruption is cut off first."""

    def __init__(self, path, columns):
        self.columns = list(columns)
        if os.path.dirname(path):
            os.makedirs(os.path.dirname(path), exist_ok=True)
        rows = read_rows(path, self.columns)
        fresh = not os.path.exists(path) or os.path.getsize(path) == 0
        if not fresh:
            # Rewrite the complete rows only: drops a torn line, keeps every finished run.
            with open(path, "w", newline="") as f:
                w = csv.writer(f, lineterminator="\n")
                w.writerow(self.columns)
                w.writerows([r[c] for c in self.columns] for r in rows)
        self.f = open(path, "a", newline="")
        self.w = csv.writer(self.f, lineterminator="\n")
        if fresh:
            self.w.writerow(self.columns)
            self.f.flush()

    def write(self, rec):
        self.w.writerow(row_of(rec, self.columns))
        self.f.flush()

    def close(self):
        self.f.close()


def number(text):
    """A table cell as a float (empty: NaN)."""
    return math.nan if text == "" else float(text)
