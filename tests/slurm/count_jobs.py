"""Count jobs and cluster submissions in a Snakemake dry run's output (read from stdin).

Prints "JOBS SUBMISSIONS": JOBS is the dry run's total less the jobs that run nothing
(target rules such as `all`, which have no output and are never submitted); SUBMISSIONS
counts each group job once and every ungrouped job that has an output once.
With --by-rule, prints one "rule jobs" line per rule instead.
"""

import re
import sys


def parse(text):
    """Per job: [rule, group number or None, has_output]."""
    jobs, group_open, current, n_groups = [], False, None, 0
    for line in text.splitlines():
        if re.search(r"\] Group job \S+", line):
            group_open = True
            n_groups += 1
            continue
        if re.match(r"^\[.*\]\s*$", line):  # a new top-level block (timestamp line)
            group_open = False
            continue
        m = re.match(r"^(\s*)(?:local)?(?:rule|checkpoint) (\S+):\s*$", line)
        if m:
            group = n_groups if group_open and m.group(1) else None
            current = [m.group(2), group, False]
            jobs.append(current)
            continue
        if current is not None and re.match(r"^\s+output:", line):
            current[2] = True
    return jobs


def main():
    jobs = parse(sys.stdin.read())
    real = [j for j in jobs if j[2]]
    if "--by-rule" in sys.argv[1:]:
        counts = {}
        for rule, _, _ in real:
            counts[rule] = counts.get(rule, 0) + 1
        for rule, n in counts.items():
            print(rule, n)
        return
    print(len(real), count_submissions(jobs))


def count_submissions(jobs):
    """Each group job once, each ungrouped job that runs something once."""
    groups = {group for _, group, _ in jobs if group is not None}
    singles = sum(1 for _, group, has_output in jobs if group is None and has_output)
    return len(groups) + singles


if __name__ == "__main__":
    main()
