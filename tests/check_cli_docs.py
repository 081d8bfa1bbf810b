#!/usr/bin/env python3
"""Holds docs/cli.md to the reliefdf command line (standard library only).

    check_cli_docs.py flags RELIEFDF DOCS_CLI_MD
        Every flag `reliefdf <command> --help` lists is in the flag table of docs/cli.md's section
        "## reliefdf <command>", and every flag there is in --help, for every command --help names
        (and for `reliefdf` itself).

    check_cli_docs.py manifest-keys RELIEFDF DOCS_CLI_MD WORK_DIR
        The keys docs/cli.md lists under "### Manifest keys" are the keys `bake --manifest` accepts:
        each documented key, set to its documented example in an entry of its own, passes the
        manifest's checks (the run stops at the entry's missing input, before any bake), every
        long flag of `bake --help` that is not documented as a key is refused as an unknown key, and
        all the examples together make a real (tiny) bake.

A flag table is a Markdown table whose header's first cell is "flag"; the flags of a row are the
`-x` and `--xyz` words in backticks in its first cell. Exits 1 naming every difference.
"""
import json
import re
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

FLAG = re.compile(r"(?<![\w-])--?[A-Za-z0-9][\w-]*")


def fail(problems):
    for problem in problems:
        print("docs/cli.md: " + problem, file=sys.stderr)
    sys.exit(1)


def run(command, cwd=None):
    return subprocess.run(command, cwd=cwd, capture_output=True, text=True, timeout=300)


def help_text(cli, command):
    result = run([cli, *command, "--help"])
    if result.returncode != 0:
        fail([f"`{' '.join(['reliefdf', *command, '--help'])}` exited {result.returncode}: {result.stderr.strip()}"])
    return result.stdout


def help_sections(text):
    """{section title: [lines]} of CLI11's help ("Options:", "Subcommands:", ...)."""
    sections, current = {}, None
    for line in text.splitlines():
        if line and not line[0].isspace() and line.endswith(":"):
            current = line[:-1]
            sections[current] = []
        elif current is not None:
            sections[current].append(line)
    return sections


def help_flags(text):
    """The flags of the help's option lines: two spaces, then the names, comma-separated."""
    flags = set()
    for line in help_sections(text).get("Options", []):
        match = re.match(r"^  (-\S+)", line)
        if match:
            flags.update(name for name in match.group(1).split(",") if name.startswith("-"))
    return flags


def help_commands(text):
    return [line.split()[0] for line in help_sections(text).get("Subcommands", []) if line.startswith("  ") and line.split()]


def cells(line):
    return [cell.strip() for cell in line.strip().strip("|").split("|")]


def backticked(cell):
    return re.findall(r"`([^`]*)`", cell)


def doc_tables(path):
    """[(section, subsection, header cells, [row cells])] of every table in the document."""
    tables, section, subsection = [], None, None
    lines = path.read_text(encoding="utf-8").splitlines()
    in_code = False
    i = 0
    while i < len(lines):
        line = lines[i]
        if line.startswith("```"):
            in_code = not in_code
        elif not in_code and line.startswith("## "):
            section, subsection = line[3:].strip(), None
        elif not in_code and line.startswith("### "):
            subsection = line[4:].strip()
        elif (not in_code and line.startswith("|") and i + 1 < len(lines)
              and re.fullmatch(r"\|(\s*:?-+:?\s*\|)+", lines[i + 1].strip())):
            header, rows = cells(line), []
            i += 2
            while i < len(lines) and lines[i].startswith("|"):
                rows.append(cells(lines[i]))
                i += 1
            tables.append((section, subsection, header, rows))
            continue
        i += 1
    return tables


def doc_flags(path):
    """{command words: set of flags} from the "## reliefdf ..." sections' flag tables."""
    documented = {}
    for section, _, header, rows in doc_tables(path):
        if header[0].lower() != "flag":
            continue
        if section is None or not section.startswith("reliefdf"):
            fail([f"a flag table outside a '## reliefdf <command>' section (under '{section}')"])
        flags = documented.setdefault(tuple(section.split()[1:]), set())
        for row in rows:
            for quoted in backticked(row[0]):
                flags.update(FLAG.findall(quoted))
    return documented


def check_flags(cli, doc):
    documented = doc_flags(doc)
    top = help_text(cli, [])
    commands = [()] + [(name,) for name in help_commands(top)]
    problems = []
    if len(commands) < 2:
        problems.append("`reliefdf --help` names no commands")
    for command in commands:
        title = " ".join(["reliefdf", *command])
        actual = help_flags(help_text(cli, list(command)))
        listed = documented.get(command)
        if not actual:
            problems.append(f"`{title} --help` lists no flags (the help's format changed?)")
        if listed is None:
            problems.append(f"no section '## {title}' with a flag table")
            continue
        if not listed:
            problems.append(f"'## {title}' documents no flags")
        for flag in sorted(actual - listed):
            problems.append(f"'## {title}' lacks {flag}, which `{title} --help` lists")
        for flag in sorted(listed - actual):
            problems.append(f"'## {title}' documents {flag}, which `{title} --help` does not list")
        print(f"{title}: {len(actual)} flags in --help, {len(listed)} documented")
    for command in sorted(set(documented) - set(commands)):
        problems.append(f"'## {' '.join(['reliefdf', *command])}' documents a command `reliefdf --help` does not name")
    if problems:
        fail(problems)


def doc_manifest_keys(path):
    """{key: (JSON type, example value)} from the "Manifest keys" table."""
    keys, problems = {}, []
    for section, subsection, header, rows in doc_tables(path):
        if section != "reliefdf bake" or subsection != "Manifest keys" or header[0].lower() != "key":
            continue
        for row in rows:
            names, examples = backticked(row[0]), backticked(row[2]) if len(row) > 2 else []
            if len(names) != 1 or len(examples) != 1:
                problems.append(f"manifest key row '{'|'.join(row)}' needs one `key` and one `example`")
                continue
            kind = row[1].split()[0] if row[1].split() else ""
            try:
                example = json.loads(examples[0])
            except json.JSONDecodeError:
                problems.append(f"manifest key '{names[0]}': example {examples[0]} is not JSON")
                continue
            actual = "boolean" if isinstance(example, bool) else "number" if isinstance(example, (int, float)) else \
                "string" if isinstance(example, str) else type(example).__name__
            if kind != actual:
                problems.append(f"manifest key '{names[0]}': documented as {kind or 'no type'}, its example is a {actual}")
            keys[names[0]] = (kind, example)
    if problems:
        fail(problems)
    return keys


def bake_manifest(cli, work, name, entry):
    manifest = work / f"{name}.json"
    manifest.write_text(json.dumps({"bakes": [entry]}), encoding="utf-8")
    return run([cli, "bake", "--manifest", str(manifest), "--quiet"], cwd=work)


def check_manifest_keys(cli, doc, work):
    work.mkdir(parents=True, exist_ok=True)
    keys = doc_manifest_keys(doc)
    problems = []
    for required in ("input", "output"):
        if required not in keys:
            problems.append(f"the manifest keys lack '{required}'")
    options = {key: value for key, (_, value) in keys.items() if key not in ("input", "output")}
    if not options:
        fail(problems + ["'### Manifest keys' under '## reliefdf bake' lists no bake flags"])
    missing = work / "missing-input.png"
    if missing.exists():
        missing.unlink()
    base = {"input": missing.name, "output": "refused.vdb"}

    def unknown(result, key):
        return f"unknown key '{key}'" in result.stderr

    # The control: a key no flag has is refused as unknown, so the checks below can see refusals.
    control = bake_manifest(cli, work, "control", {**base, "no-such-flag": 1})
    if control.returncode != 2 or not unknown(control, "no-such-flag"):
        fail([f"a manifest with the key 'no-such-flag' was not refused as an unknown key "
              f"(exit {control.returncode}: {control.stderr.strip()})"])

    # Each documented key alone: known, and its example of the right type. Each run is a process
    # start (about 0.5 s) and a parse, so two at a time.
    with ThreadPoolExecutor(max_workers=2) as pool:
        key_results = dict(zip(sorted(options), pool.map(
            lambda key: bake_manifest(cli, work, "key-" + key, {**base, key: options[key]}), sorted(options))))
    for key, result in key_results.items():
        passed_checks = result.returncode == 1 and "1 of 1 bakes failed" in result.stderr
        if unknown(result, key):
            problems.append(f"manifest key '{key}' is documented, but the manifest parser refuses it as unknown")
        elif re.search(rf"'{re.escape(key)}' is (a|an) \w+, expected", result.stderr):
            problems.append(f"manifest key '{key}': the parser refuses the documented type: {result.stderr.strip()}")
        elif not passed_checks and result.returncode != 2:
            problems.append(f"manifest key '{key}': unexpected exit {result.returncode}: {result.stderr.strip()}")

    # Every long flag of `bake --help` that is not a documented key is refused as unknown.
    flags = sorted(flag[2:] for flag in help_flags(help_text(cli, ["bake"])) if flag.startswith("--"))
    if not flags:
        problems.append("`reliefdf bake --help` lists no long flags")
    others = [flag for flag in flags if flag not in keys]
    with ThreadPoolExecutor(max_workers=2) as pool:
        flag_results = list(pool.map(lambda flag: bake_manifest(cli, work, "flag-" + flag, {**base, flag: True}), others))
    for flag, result in zip(others, flag_results):
        if not unknown(result, flag):
            problems.append(f"the manifest parser accepts '{flag}' (bake --{flag}), which '### Manifest keys' does not list")

    # All the examples in one entry: a real bake of the sample map, as the table says they fit together.
    data = Path(__file__).resolve().parent.parent / "data" / "bricks.png"
    output = work / "all-keys.ktx2"  # the format that takes `bits` (the `half` example is off)
    if output.exists():
        output.unlink()
    result = bake_manifest(cli, work, "all-keys", {**options, "input": str(data), "output": output.name})
    if result.returncode != 0 or not output.exists():
        problems.append(f"the manifest keys' examples together do not bake data/bricks.png "
                        f"(exit {result.returncode}): {result.stderr.strip()}")
    if problems:
        fail(problems)
    print(f"{len(options)} documented manifest keys accepted (+ input, output); "
          f"{len(others)} other bake flags refused as unknown keys: {', '.join(others)}")


def main(argv):
    if len(argv) > 2 and "/" in argv[2]:
        argv[2] = str(Path(argv[2]).resolve())  # the manifest runs change directory
    if len(argv) == 4 and argv[1] == "flags":
        check_flags(argv[2], Path(argv[3]))
    elif len(argv) == 5 and argv[1] == "manifest-keys":
        check_manifest_keys(argv[2], Path(argv[3]), Path(argv[4]))
    else:
        sys.exit(__doc__)


if __name__ == "__main__":
    main(sys.argv)
