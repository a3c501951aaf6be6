"""Check the SLURM jobs of a run: all COMPLETED, and the rules' resources reached sbatch.

    scontrol -o show job | python tests/slurm/check_jobs.py N_EXPECTED

Reads `scontrol -o show job` (finished jobs stay listed for MinJobAge seconds) and
prints one line per rule: jobs, state, CPUs, memory, time limit. The heavy rules must
carry their declared resources (threads -> --cpus-per-task, mem_mb -> --mem,
runtime -> --time; workflow/rules/*.smk). Exit 0 if all is well, 1 otherwise.
"""

from __future__ import annotations

import re
import sys
from collections import defaultdict

# rule -> (CPUs, memory, time limit) as declared in workflow/rules/*.smk + config/test.yaml
EXPECTED = {
    "simulate_vf": ("1", "4000M", "02:00:00"),  # config/test.yaml: threads.simulate = 1
    "simulate_meso": ("1", "4000M", "02:00:00"),
    "reconstruct_shape": ("2", "3000M", "00:30:00"),
    "export_step": ("1", "1500M", "00:05:00"),
    "synthetic_embryo": ("1", "1000M", "00:10:00"),
    "sweep_point": ("1", "4000M", "04:00:00"),  # config/sweep_test.yaml's four points
}


def main() -> int:
    n_expected = int(sys.argv[1])
    jobs = []
    for line in sys.stdin:
        fields = dict(re.findall(r"(\w+)=(\S*)", line))
        if "JobId" in fields:
            jobs.append(fields)
    problems = []
    by_rule: dict[str, list[dict]] = defaultdict(list)
    for job in jobs:
        m = re.match(r"rule_([A-Za-z0-9_]+?)_wildcards_", job.get("Comment", "") + "_wildcards_")
        by_rule[m.group(1) if m else "?"].append(job)
        if job.get("JobState") != "COMPLETED":
            problems.append(f"job {job['JobId']} ({job.get('Comment')}) is {job.get('JobState')}")
    for rule, rows in sorted(by_rule.items()):
        seen = sorted({(r["NumCPUs"], r.get("MinMemoryNode", "?"), r["TimeLimit"]) for r in rows})
        done = sum(r["JobState"] == "COMPLETED" for r in rows)
        print(
            f"  {rule:18s} {len(rows)} job(s) COMPLETED={done}"
            f"  cpus/mem/time {', '.join('/'.join(s) for s in seen)}"
        )
        if rule in EXPECTED and seen != [EXPECTED[rule]]:
            problems.append(f"{rule}: resources {seen}, expected {EXPECTED[rule]}")
    if len(jobs) != n_expected:
        problems.append(f"{len(jobs)} jobs in scontrol, {n_expected} submitted")
    for p in problems:
        print(f"  JOB PROBLEM {p}")
    print(f"jobs: {len(jobs)} SLURM jobs, {len(by_rule)} rules, {len(problems)} problems")
    return 0 if not problems else 1


if __name__ == "__main__":
    sys.exit(main())
