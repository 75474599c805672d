#!/usr/bin/env python3
"""Name, in each committed record's command, the learner choices it ran with that today's
defaults no longer give (issue 31: every recorded command reruns as written).

Usage (from the repository root): python3 docs/tools/pin_defaults.py [--write]

For each docs/results/**/results.json it works out what the record ran:
  * the protocol: every run's `protocol` (absent: `paper`, which results leave out);
  * the net: every run's `net`;
  * `--act` / `--ask`, which a run does not record: the command's flags if it gives them, else
    the defaults of the commit that made the record (the newest commit that changed its runs,
    not only its command line; found with git): `soft` and `struggles` before e5c622c (class-fcn
    the default net; new runs act optimally and ask where the reward is ambiguous), the
    protocol's own after it (ProtocolVariant::default_act / default_ask: `soft`/`struggles`
    under `paper`, `optimal`/`ambiguous` under the others).
It then reads the command as today's `hiirl experiment` would (no `--protocol`: `robust`; no
`--net`: the protocol's default net, ProtocolVariant::default_net; no `--act`/`--ask`: the
protocol's) and prints, per record, the flags that make the two agree, `--protocol` first (it
moves the other defaults). With --write it appends them to the command in results.json and in
summary.md's `Command:` line, touching nothing else. Run again, it finds nothing to add.

What a flag cannot give is not added: e.g. `robust` before e5c622c did not re-attempt the starts
it had passed after a new answer (ProtocolVariant::recheck_passed), and no flag turns that off.
"""
import glob
import json
import subprocess
import sys

# The commit that made class-fcn, `--act optimal` and `--ask ambiguous` the defaults of new runs.
NEW_DEFAULTS = "e5c622c569e619a7aad821e3019d267026d8f8e9"
TODAY_PROTOCOL = "robust"


def default_net(protocol):
    return "map-fcn" if protocol == "paper" else "class-fcn"


def default_act(protocol):
    return "soft" if protocol == "paper" else "optimal"


def default_ask(protocol):
    return "struggles" if protocol == "paper" else "ambiguous"


def git(*args):
    return subprocess.run(["git", *args], capture_output=True, text=True)


def flags_of(command):
    """The command's `--flag value` pairs (and `--flag=value`)."""
    words = command.split()
    out = {}
    for i, w in enumerate(words):
        if not w.startswith("--"):
            continue
        if "=" in w:
            k, v = w[2:].split("=", 1)
            out[k] = v
        elif i + 1 < len(words) and not words[i + 1].startswith("--"):
            out[w[2:]] = words[i + 1]
    return out


def runs_only(text):
    d = json.loads(text)
    d.pop("command", None)
    return d


def making_commit(path):
    """The newest commit that changed the record's runs (not only its command line)."""
    commits = git("log", "--format=%H", "--", path).stdout.split()
    for c in commits:
        now = git("show", f"{c}:{path}")
        before = git("show", f"{c}^:{path}")
        if before.returncode != 0 or runs_only(now.stdout) != runs_only(before.stdout):
            return c
    sys.exit(f"{path}: no commit made it (not committed?)")


def one(values, what, path):
    if len(values) != 1:
        sys.exit(f"{path}: runs of more than one {what}: {sorted(values)}")
    return next(iter(values))


def needed(path):
    doc = json.load(open(path))
    runs = doc["runs"]
    protocol = one({r.get("protocol", "paper") for r in runs}, "protocol", path)
    net = one({r["net"] for r in runs}, "net", path)
    given = flags_of(doc["command"])
    made = making_commit(path)
    old = made != NEW_DEFAULTS and git("merge-base", "--is-ancestor", made, NEW_DEFAULTS).returncode == 0
    act = given.get("act", "soft" if old else default_act(protocol))
    ask = given.get("ask", "struggles" if old else default_ask(protocol))
    # Today's reading of the command, and the flags that make it what the record ran.
    add = []
    today_protocol = given.get("protocol", TODAY_PROTOCOL)
    if today_protocol != protocol:
        add.append(("protocol", protocol))
    for flag, ran, today in [
        ("net", net, given.get("net", default_net(protocol))),
        ("act", act, given.get("act", default_act(protocol))),
        ("ask", ask, given.get("ask", default_ask(protocol))),
    ]:
        if ran != today:
            add.append((flag, ran))
    return doc, made[:7], add


def main():
    write = "--write" in sys.argv[1:]
    rows = []
    for path in sorted(glob.glob("docs/results/**/results.json", recursive=True)):
        doc, made, add = needed(path)
        extra = " ".join(f"--{k} {v}" for k, v in add)
        rows.append((path[len("docs/results/"):-len("/results.json")], made, extra))
        if not (write and add):
            continue
        old_cmd = doc["command"]
        new_cmd = f"{old_cmd} {extra}"
        text = open(path).read()
        line = json.dumps(old_cmd)
        if text.count(line) != 1:
            sys.exit(f"{path}: the command is not once in the file as written")
        open(path, "w").write(text.replace(line, json.dumps(new_cmd)))
        md = path[: -len("results.json")] + "summary.md"
        mtext = open(md).read()
        old_line = f"Command: `{old_cmd}`"
        if mtext.count(old_line) != 1:
            sys.exit(f"{md}: the command line is not once in the file as results.json has it")
        open(md, "w").write(mtext.replace(old_line, f"Command: `{new_cmd}`"))
    width = max(len(r[0]) for r in rows)
    for name, made, extra in rows:
        print(f"{name:<{width}}  {made}  {extra or '-'}")
    counts = {}
    for _, _, extra in rows:
        counts[extra or "(nothing)"] = counts.get(extra or "(nothing)", 0) + 1
    print()
    for extra, n in sorted(counts.items(), key=lambda kv: -kv[1]):
        print(f"{n:3} records: {extra}")
    print(f"{len(rows)} records{', written' if write else ' (dry run; --write appends)'}")


if __name__ == "__main__":
    main()
