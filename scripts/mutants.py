"""The mutation-testing report of docs/src/developer/mutation.md, summarised and generated.

    scripts/mutants.sh             # run cargo-mutants (slow), then `mutants.py --write`
    scripts/mutants.py --write     # summarise target/mutation/*/mutants.out into mutants.json, render
    scripts/mutants.py --render    # regenerate the page's blocks from mutants.json only
    scripts/mutants.py --check     # the page's blocks are what mutants.json renders to
    scripts/mutants.py --retest RUN  # (for mutants.sh) RUN's next re-test and what it re-tests

cargo-mutants writes, per part (`control`: crates/keso-control; `glue`: fmus/KesoAsmc/src/model.rs),
target/mutation/<part>/mutants.out/outcomes.json: one record per mutant with its outcome
(CaughtMutant, MissedMutant, Unviable = does not build, Timeout); a run of one file of a part
(`scripts/mutants.sh file`) target/mutation/<part>-file-<stem>/, whose counts replace the full
run's for that file. `scripts/mutants.sh retest` re-tests the mutants a run missed that no
earlier re-test caught and that have no reason (after new tests were written) into
<run>-retest/, <run>-retest2/, ... The compact summary docs/src/developer/mutants.json keeps the
counts per file and outcome, the names of the missed and timed-out mutants, what the re-test
gave for them, the run times, the mutants the configuration (.cargo/mutants.toml) excludes with
their counts, the test that now kills each mutant the re-test caught, and, kept by hand from
run to run, the `reasons`: for each mutant still missed, why it is equivalent. The blocks of the page are rendered from
it between `<!-- BEGIN mutants NAME ... -->` and `<!-- END mutants NAME -->`; `--check` fails
when they differ, or when a missed mutant has no reason.
"""
from __future__ import annotations

import argparse
import datetime
import fnmatch
import json
import pathlib
import re
import subprocess
import sys
import tomllib

from keso_asmc.docgen import Block, render

ROOT = pathlib.Path(__file__).resolve().parent.parent
PAGE = ROOT / "docs" / "src" / "developer" / "mutation.md"
DATA = ROOT / "docs" / "src" / "developer" / "mutants.json"
OUT = ROOT / "target" / "mutation"  # (target/mutants/ is the `mutants` profile's build)
CONFIG = ROOT / ".cargo" / "mutants.toml"
COMMAND = "scripts/mutants.sh"

# The parts of the run: what cargo-mutants is given (as in scripts/mutants.sh) and the title.
PARTS = {
    "control": (["-p", "keso-control"], "control core (crates/keso-control)"),
    "glue": (["-p", "keso-asmc-fmu", "-f", "fmus/KesoAsmc/src/model.rs"], "KesoAsmc FMU glue (fmus/KesoAsmc/src/model.rs)"),
}
OUTCOMES = {"CaughtMutant": "caught", "MissedMutant": "missed", "Unviable": "unviable", "Timeout": "timeout"}
COLUMNS = ["caught", "missed", "timeout", "unviable"]


# ------------------------------------------------------------------------------------------
# Summarising a run
# ------------------------------------------------------------------------------------------


def mutants_of(outcomes: dict) -> list[tuple[str, str, str]]:
    """(file, name, outcome) of every mutant record of an outcomes.json."""
    return [(f, n, o) for f, n, o, _ in records(outcomes)]


def records(outcomes: dict) -> list[tuple[str, str, str, str | None]]:
    """(file, name, outcome, log path) of every mutant record of an outcomes.json."""
    rows = []
    for o in outcomes["outcomes"]:
        s = o["scenario"]
        if not isinstance(s, dict) or "Mutant" not in s:
            continue  # the baseline
        m = s["Mutant"]
        rows.append((m["file"], m["name"], OUTCOMES.get(o["summary"], o["summary"]), o.get("log_path")))
    return rows


FAIL = re.compile(r"^\s+FAIL \[[^\]]*\] \([^)]*\) (\S+) (\S+)\s*$")


def first_failure(log: pathlib.Path) -> str | None:
    """The first test nextest reports failing in a mutant's log, as `binary::test`."""
    if not log.exists():
        return None
    for line in log.read_text(errors="replace").splitlines():
        m = FAIL.match(line)
        if m:
            return f"{m.group(1).split('::', 1)[-1]}::{m.group(2)}"
    return None


def excluded(part: str) -> list[dict]:
    """The mutants the configuration excludes, per exclusion, counted from the list cargo-mutants
    gives without the configuration."""
    cfg = tomllib.loads(CONFIG.read_text())
    args, _ = PARTS[part]
    listed = subprocess.run(["cargo", "mutants", "--list", "--no-config", *args], cwd=ROOT,
                            capture_output=True, text=True, check=True).stdout.splitlines()
    out = []
    for glob in cfg.get("exclude_globs", []):
        n = sum(1 for line in listed if fnmatch.fnmatch(line.split(":", 1)[0], glob))
        if n:
            out.append({"by": f"exclude_globs {glob}", "mutants": n})
    for rx in cfg.get("exclude_re", []):
        n = sum(1 for line in listed
                if re.search(rx, line) and not any(fnmatch.fnmatch(line.split(":", 1)[0], g)
                                                   for g in cfg.get("exclude_globs", [])))
        if n:
            out.append({"by": f"exclude_re {rx}", "mutants": n})
    return out


def seconds(outcomes: dict) -> int:
    """The run's wall time, baseline build included."""
    t = [datetime.datetime.fromisoformat(outcomes[k][:26].rstrip("Z") + "+00:00") for k in ("start_time", "end_time")]
    return round((t[1] - t[0]).total_seconds())


def load(run: pathlib.Path) -> dict:
    """The outcomes.json of a finished run (a run still going, or stopped, is refused: its
    counts would be partial)."""
    path = run / "mutants.out" / "outcomes.json"
    o = json.loads(path.read_text())
    if not o.get("end_time"):
        raise SystemExit(f"{path}: the run has not finished (no end_time)")
    return o


def runs_of(part: str) -> list[pathlib.Path]:
    """The part's runs: its full run, then its file runs (`scripts/mutants.sh file`), each of
    which replaces the full run's counts for its file."""
    dirs = [OUT / part] + sorted(OUT.glob(f"{part}-file-*"))
    return [d for d in dirs if d.is_dir() and not RETEST.search(d.name) and (d / "mutants.out").is_dir()]


RETEST = re.compile(r"-retest\d*$")


def retests_of(run: pathlib.Path) -> list[pathlib.Path]:
    """The re-tests of a run, in order: <run>-retest, <run>-retest2, ..."""
    out = []
    while True:
        d = run.parent / f"{run.name}-retest{len(out) + 1 if out else ''}"
        if not (d / "mutants.out" / "outcomes.json").exists():
            return out
        out.append(d)


def still_missed(run: pathlib.Path) -> tuple[list[str], pathlib.Path]:
    """The mutants of a run that it missed or timed out, that no re-test of it has caught yet and
    that mutants.json gives no reason for (equivalent), and the directory of its next re-test."""
    reasons = json.loads(DATA.read_text()).get("reasons", {}) if DATA.exists() else {}
    # A mutant with a reason is equivalent: it is not re-tested.
    todo = [n for _, n, o in mutants_of(load(run)) if o in ("missed", "timeout") and not reasons.get(n)]
    done = retests_of(run)
    for t in done:
        again = {n: o for _, n, o in mutants_of(load(t))}
        todo = [n for n in todo if again.get(n, "missed") != "caught"]
    return todo, run.parent / f"{run.name}-retest{len(done) + 1 if done else ''}"


def exact(name: str) -> str:
    """A regex (Rust regex syntax, as cargo-mutants' -F takes) matching exactly `name`."""
    return "^" + "".join("\\" + ch if ch in "\\.+*?()|[]{}^$" else ch for ch in name) + "$"


def summarise(part: str) -> dict | None:
    runs = runs_of(part)
    if not runs or runs[0].name != part:
        return None  # no full run of the part here: the summary keeps what it has
    files: dict[str, dict[str, int]] = {}
    names: dict[str, list[str]] = {"missed": [], "timeout": []}
    outcomes: dict[str, str] = {}
    killed_by: dict[str, str | None] = {}
    scopes = []
    for run in runs:
        o = load(run)
        recs = records(o)
        mine = {f for f, _, _, _ in recs}
        if run.name != part:
            # A file run: its file's mutants are these, not the full run's (if it had them).
            for f in mine:
                files.pop(f, None)
            for k in names:
                names[k] = [n for n in names[k] if n.split(":", 1)[0] not in mine]
        for file, name, outcome, _ in recs:
            counts = files.setdefault(file, {c: 0 for c in COLUMNS})
            counts[outcome] = counts.get(outcome, 0) + 1
            if outcome in names:
                names[outcome].append(name)
        retests = []
        for t in retests_of(run):
            r = load(t)
            retests.append({"start": r["start_time"][:19] + "Z", "seconds": seconds(r),
                            "mutants": len(records(r))})
            for _, name, outcome, log in records(r):
                if outcomes.get(name) == "caught":
                    # Caught by an earlier re-test (cargo-mutants 27's -F lets every "delete
                    # field" mutant through, so later re-tests run some again): that one counts.
                    continue
                outcomes[name] = outcome
                if outcome == "caught" and log:
                    # The test that now fails on it.
                    killed_by[name] = first_failure(t / "mutants.out" / log)
        scopes.append({"run": run.name, "file": None if run.name == part else sorted(mine)[0],
                       "cargo_mutants": o["cargo_mutants_version"], "start": o["start_time"][:19] + "Z",
                       "seconds": seconds(o), "retests": retests})
    # Every file the configuration mutates must be in a run: a summary without one would
    # present a partial run as the whole part.
    args, _ = PARTS[part]
    listed = subprocess.run(["cargo", "mutants", "--list", *args], cwd=ROOT, capture_output=True,
                            text=True, check=True).stdout.splitlines()
    unrun = sorted({line.split(":", 1)[0] for line in listed} - set(files))
    if unrun:
        raise SystemExit(f"{part}: no run has the mutants of {', '.join(unrun)} (mutated by "
                         f"{CONFIG.relative_to(ROOT)}); run {COMMAND} file {part} <path>")
    missed = set(names["missed"] + names["timeout"])
    full = scopes[0]
    d = {
        "cargo_mutants": full["cargo_mutants"],
        "start": full["start"],
        "seconds": full["seconds"],
        "runs": scopes,
        "files": files,
        "missed": sorted(names["missed"]),
        "timeout": sorted(names["timeout"]),
        "excluded": excluded(part),
    }
    if any(s["retests"] for s in scopes):
        d["retest"] = {"outcomes": {n: o for n, o in outcomes.items() if n in missed},
                       "killed_by": {n: k for n, k in killed_by.items() if n in missed and outcomes[n] == "caught"}}
    return d


# ------------------------------------------------------------------------------------------
# Rendering
# ------------------------------------------------------------------------------------------


def now(p: dict, name: str) -> str:
    """The outcome of a mutant the full run missed or timed out, after the re-test if any."""
    return p.get("retest", {}).get("outcomes", {}).get(name, "missed" if name in p["missed"] else "timeout")


def pct(a: int, b: int) -> str:
    return f"{100 * a / b:.1f} %" if b else "–"


def minutes(s) -> str:
    return f"{s / 60:.0f} min" if s is not None else "not recorded"


def render_summary(d: dict) -> str:
    lines = ["| part | file | mutants | caught | missed | timeout | unviable | caught of viable |",
             "|---|---|---|---|---|---|---|---|"]
    notes = []
    for part, (_, title) in PARTS.items():
        p = d["parts"].get(part)
        if p is None:
            lines.append(f"| {title} | – | not run | | | | | |")
            continue
        total = {c: 0 for c in COLUMNS}
        for file in sorted(p["files"]):
            c = p["files"][file]
            for k in COLUMNS:
                total[k] += c[k]
            viable = c["caught"] + c["missed"] + c["timeout"]
            lines.append(f"| {part} | `{file.rsplit('/', 1)[-1]}` | {sum(c.values())} | "
                         + " | ".join(str(c[k]) for k in COLUMNS) + f" | {pct(c['caught'], viable)} |")
        viable = total["caught"] + total["missed"] + total["timeout"]
        lines.append(f"| **{part}** | **all** | **{sum(total.values())}** | "
                     + " | ".join(f"**{total[k]}**" for k in COLUMNS) + f" | **{pct(total['caught'], viable)}** |")
        rest = [n for n in p["missed"] + p["timeout"] if now(p, n) in ("missed", "timeout")]
        runs = p.get("runs") or [{"file": None, "start": p["start"], "seconds": p["seconds"], "retests": []}]
        line = (f"- {title}: cargo-mutants {p['cargo_mutants']}, started {p['start']}, "
                f"{minutes(p['seconds'])} on one core")
        for r in runs[1:]:
            line += (f"; `{r['file'].rsplit('/', 1)[-1]}` in a run of its own (started {r['start']}, "
                     f"{minutes(r['seconds'])}; its row is from that run)")
        retests = [t for r in runs for t in r["retests"]]
        if "retest" in p:
            killed = len(p["missed"]) + len(p["timeout"]) - len(rest)
            when = "; ".join(f"{t['start']}, {t['mutants']} mutants, {minutes(t['seconds'])}" for t in retests)
            line += (f"; after the new tests, {killed} of the {len(p['missed']) + len(p['timeout'])} missed or "
                     f"timed-out mutants are caught (re-tests: {when}): "
                     f"{pct(total['caught'] + killed, viable)} of the viable mutants caught, {len(rest)} left "
                     "(below, each with its reason)")
        notes.append(line)
    return "\n".join(lines) + "\n\n" + "\n".join(notes) + "\n"


def render_missed(d: dict) -> str:
    lines = ["| part | mutant | run | after the new tests | why |", "|---|---|---|---|---|"]
    reasons = d.get("reasons", {})
    for part in PARTS:
        p = d["parts"].get(part)
        if p is None:
            continue
        for name in p["missed"] + p["timeout"]:
            full = "missed" if name in p["missed"] else "timeout"
            after = now(p, name) if "retest" in p else "not re-tested"
            killer = p.get("retest", {}).get("killed_by", {}).get(name)
            why = reasons.get(name) or (f"new test; the first to fail on it: `{killer}`" if killer else "**no reason given**")
            cell = name.replace("|", "\\|")  # `||` would split the table's cells
            lines.append(f"| {part} | `{cell}` | {full} | {after} | {why.replace('|', chr(92) + '|')} |")
    if len(lines) == 2:
        lines.append("| | none | | | |")
    return "\n".join(lines) + "\n"


def render_excluded(d: dict) -> str:
    lines = ["| part | excluded by (.cargo/mutants.toml) | mutants |", "|---|---|---|"]
    for part in PARTS:
        p = d["parts"].get(part)
        for e in (p or {}).get("excluded", []):
            by = e["by"].replace("|", "\\|")  # a regex's | would split the table's cell
            lines.append(f"| {part} | `{by}` | {e['mutants']} |")
    return "\n".join(lines) + "\n"


BLOCKS = {"summary": render_summary, "missed": render_missed, "excluded": render_excluded}


def blocks(d: dict) -> list[Block]:
    return [Block(PAGE, f"mutants {name}", fn(d).removesuffix("\n"), COMMAND, "scripts/mutants.py --check")
            for name, fn in BLOCKS.items()]


def rendered(page: str, d: dict) -> str:
    return render(page, blocks(d))


def unexplained(d: dict) -> list[str]:
    """The missed or timed-out mutants that neither a new test kills nor a reason explains."""
    reasons = d.get("reasons", {})
    return [n for p in d["parts"].values() for n in p["missed"] + p["timeout"]
            if not reasons.get(n) and now(p, n) != "caught"]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    g = ap.add_mutually_exclusive_group(required=True)
    g.add_argument("--check", action="store_true", help="fail if the page's blocks are not what mutants.json renders to")
    g.add_argument("--render", action="store_true", help="regenerate the page's blocks from mutants.json")
    g.add_argument("--write", action="store_true", help="summarise target/mutation/ into mutants.json, then render")
    g.add_argument("--retest", metavar="RUN", type=pathlib.Path,
                   help="(for scripts/mutants.sh) print the directory of RUN's next re-test, then a regex "
                        "for each mutant of RUN still missed or timed out")
    args = ap.parse_args(argv)
    if args.retest:
        todo, nxt = still_missed(args.retest)
        print(nxt)
        for n in todo:
            print(exact(n))
        return 0
    old = json.loads(DATA.read_text()) if DATA.exists() else {"parts": {}, "reasons": {}}
    if args.write:
        d = {"parts": dict(old.get("parts", {})), "reasons": old.get("reasons", {})}
        for part in PARTS:
            p = summarise(part)
            if p is not None:
                d["parts"][part] = p
        DATA.write_text(json.dumps(d, indent=1, sort_keys=True) + "\n")
        print(f"wrote {DATA.relative_to(ROOT)}")
    else:
        d = old
    page = PAGE.read_text()
    new = rendered(page, d)
    if args.check:
        if new != page:
            print(f"{PAGE.relative_to(ROOT)}: the mutation blocks are not what {DATA.relative_to(ROOT)} "
                  f"renders to; run scripts/mutants.py --render", file=sys.stderr)
            return 1
        missing = unexplained(d)
        if missing:
            print(f"{DATA.relative_to(ROOT)}: no reason given for " + "; ".join(missing), file=sys.stderr)
            return 1
        print(f"{PAGE.relative_to(ROOT)}: mutation blocks up to date with {DATA.relative_to(ROOT)}")
        return 0
    PAGE.write_text(new)
    print(f"rendered {PAGE.relative_to(ROOT)}")
    missing = unexplained(d)
    if missing:
        print(f"{len(missing)} missed mutants neither killed by a re-test nor explained (add a reason "
              f"to `reasons` in {DATA.relative_to(ROOT)}), e.g. {missing[0]}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
