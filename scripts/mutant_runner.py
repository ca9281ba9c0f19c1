"""The mutation check both kernel scripts run (scripts/mutants.py for
shaders/lane.wgsl, scripts/classify_mutants.py for shaders/classify.wgsl).

A mutant is one exact edit of the kernel (the edit must match exactly
once, so a mutant cannot silently become a no-op when the kernel changes).
The mutated kernel is written to a temporary file and compiled at run time
through the environment variable the binary reads for that kernel (no
rebuild); the named tests run against it, fastest first, and the first
failing test kills the mutant. The unmutated kernel, through the same path,
must pass them all. A mutant whose kernel does not compile kills nothing.

Not a script of its own: the two scripts import it (their folder is on
sys.path when Python runs them).
"""

import json
import os
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def run_tests(tests, env_var=None, kernel_path=None, invalid="shader/pipeline"):
    """Runs tests, (test binary, filter) pairs, with env_var (if any)
    pointing at the kernel at kernel_path; returns the first test that
    failed (or None), and the seconds taken. A mutant that does not build
    (its output holds `invalid`) is reported as such."""
    env = dict(os.environ, SDSWEEP_REQUIRE_GPU="1")
    if env_var:
        env[env_var] = kernel_path
    t0 = time.time()
    for binary, name in tests:
        r = subprocess.run(
            ["cargo", "test", "--release", "-q", "--test", binary, "--", name],
            cwd=ROOT,
            env=env,
            capture_output=True,
            text=True,
        )
        if r.returncode != 0:
            if invalid in r.stdout + r.stderr:
                return "INVALID: the mutant does not build", time.time() - t0
            return f"{binary}::{name}", time.time() - t0
    return None, time.time() - t0


def check(kernel, env_var, tests, mutants, build, title, argv):
    """The whole check, as a script's main: argv names the mutants to run
    (all of mutants, name: (what it breaks, exact text, replacement), when
    empty); build is the cargo command that builds the test binaries once,
    outside the timed rows. Prints the baseline, the table and a last line
    "{title}: every mutant killed" or "{title}: FAILED"; returns the exit
    code: 0 when the baseline passes and every mutant is killed, 1 when not,
    2 for an unknown mutant name."""
    names = argv or list(mutants)
    unknown = [n for n in names if n not in mutants]
    if unknown:
        print(f"unknown mutants {unknown}; allowed: {', '.join(mutants)}", file=sys.stderr)
        return 2
    source = open(kernel).read()
    subprocess.run(build, cwd=ROOT, check=True)
    with tempfile.TemporaryDirectory() as tmp:
        base = os.path.join(tmp, "baseline.wgsl")
        open(base, "w").write(source)
        failed, secs = run_tests(tests, env_var, base)
        print(f"baseline (unmutated kernel): {'FAILS ' + failed if failed else 'passes'} ({secs:.0f} s)")
        ok = failed is None
        rows = []
        for name in names:
            what, old, new = mutants[name]
            count = source.count(old)
            if count != 1:
                rows.append((name, what, f"edit matches {count} times (kernel changed?)", 0.0))
                ok = False
                continue
            path = os.path.join(tmp, f"{name}.wgsl")
            open(path, "w").write(source.replace(old, new))
            killer, secs = run_tests(tests, env_var, path)
            valid = killer is not None and not killer.startswith("INVALID")
            result = f"killed by {killer}" if valid else (killer or "SURVIVED")
            rows.append((name, what, result, secs))
            ok &= valid
        width = max(len(r[1]) for r in rows)
        print(f"{'mutant':<14} {'what it breaks':<{width}}  result")
        for name, what, result, secs in rows:
            print(f"{name:<14} {what:<{width}}  {result} ({secs:.0f} s)")
    print(f"{title}:", "every mutant killed" if ok else "FAILED")
    return 0 if ok else 1


def source_check_file(name, argv):
    """The source check of scripts/mutants/NAME.json: its title, its tests
    ([binary, filter], fastest first) and its mutants (name: file, what it
    breaks, exact text, replacement), as :func:`source_check` runs them.

        scripts/NAME_mutants.py            # every mutant, prints the table
        scripts/NAME_mutants.py MUTANT...  # only these

    Exit 0 when the baseline passes and every mutant is killed, 1 otherwise
    (2: an unknown mutant)."""
    with open(os.path.join(ROOT, "scripts", "mutants", f"{name}.json")) as f:
        spec = json.load(f)
    mutants = {
        k: (m["file"], m["breaks"], m["text"], m["replacement"]) for k, m in spec["mutants"].items()
    }
    tests = [tuple(t) for t in spec["tests"]]
    return source_check(tests, mutants, spec["title"], argv)


def source_check(tests, mutants, title, argv):
    """The check of Rust-source mutants (scripts/mutants/*.json, run by
    scripts/stability_mutants.py and scripts/atlas_mutants.py): mutants,
    name: (file, what it breaks, exact text, replacement), each written into its file, the tests rebuilt and
    run against it (the first failing test kills it), the file restored
    whatever happens; the unmutated source must pass them all. argv names
    the mutants to run (all when empty). Prints the baseline, the table and
    "{title}: every mutant killed" or "{title}: FAILED"; returns 0 when
    the baseline passes and every mutant is killed, 1 when not, 2 for an
    unknown name."""
    names = argv or list(mutants)
    unknown = [n for n in names if n not in mutants]
    if unknown:
        print(f"unknown mutants {unknown}; allowed: {', '.join(mutants)}", file=sys.stderr)
        return 2
    failed, secs = run_tests(tests, invalid="error[E")
    if failed:
        print(f"baseline (unmutated source): FAILS {failed}")
        print(f"{title}: FAILED")
        return 1
    print(f"baseline (unmutated source): passes ({secs:.0f} s)")
    print(f"{'mutant':20} {'what it breaks':50} result")
    survivors = 0
    for name in names:
        path, what, text, replacement = mutants[name]
        full = os.path.join(ROOT, path)
        source = open(full).read()
        if source.count(text) != 1:
            print(f"{name:20} {what:50} STALE: the edit matches {source.count(text)} times")
            survivors += 1
            continue
        try:
            with open(full, "w") as f:
                f.write(source.replace(text, replacement))
            killer, secs = run_tests(tests, invalid="error[E")
        finally:
            with open(full, "w") as f:
                f.write(source)
        if killer is None or killer.startswith("INVALID"):
            survivors += 1
            print(f"{name:20} {what:50} SURVIVED {killer or ''}")
        else:
            print(f"{name:20} {what:50} killed by {killer} ({secs:.0f} s)")
    ok = survivors == 0
    print(f"{title}: {'every mutant killed' if ok else 'FAILED'}")
    return 0 if ok else 1
