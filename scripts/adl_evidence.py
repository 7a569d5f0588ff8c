#!/usr/bin/env python3
"""The evidence behind the real-data defaults (issue 31): runs `freexo demo --data datasets/adl`
once per setting, reads each run's OUT/adl.json, and prints, per default, a table with both
subjects side by side and a verdict.

    cargo build --release --bin freexo
    python3 scripts/adl_evidence.py            # reduced grid (--quick): about a minute
    python3 scripts/adl_evidence.py --full     # the toolbox grid: about half an hour here

Rule (paired, per test trial, the MLS-SVR: the paper's model): an option is beaten on a
subject when another option has the lower RMSE θ1 + θ2 (by more than 1 mrad) on at least 80 %
of the same test trials (4 of 5 here); it "holds" when it is available and unbeaten on both
subjects.
`centre` is an oracle (it uses the test session's angles) and is shown, never chosen. Nothing
here is chosen on one subject: a verdict names both.
"""

import argparse
import json
import os
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
MAP = ("boire=reach_to_mouth,tete=touch_head,dessiner=clean_table,dents=brush_teeth,"
       "dent=brush_teeth,manger=eat,aisselle=wash_armpit,statique=static")
SUBJECTS = ["Martin", "SLT_RD"]
USABLE_REMEDIES = ["none", "rest", "static"]


def run(freexo, out, quick, extra):
    cmd = [freexo, "demo", "--data", os.path.join(ROOT, "datasets/adl"), "--markers",
           "s2m_shoulder", "--motion-map", MAP, "--no-ik", "--no-gh-alternative", "-o", out] + extra
    if quick:
        cmd.append("--quick")
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
    with open(os.path.join(out, "adl.json"), encoding="utf-8") as f:
        return json.load(f)


def pooled(doc, remedy, subject, model="mls_svr"):
    """The pooled cross-session row of one remedy, subject and model (None when absent)."""
    for r in doc["remedies"]:
        if r["remedy"] != remedy:
            continue
        for row in r["rows"]:
            if row["subject"] == subject and row["model"] == model:
                return row
    return None


def loso(doc, remedy, subject, motion="touch_head", model="mls_svr"):
    for row in doc["leave_one_subject_out"]:
        if (row["subject"] == subject and row["model"] == model and row["motion"] == motion
                and row["protocol"].endswith("offsets " + remedy)):
            return row
    return None


def within(doc, subject, model="mls_svr"):
    rows = [r for r in doc["within"] if r["subject"] == subject and r["model"] == model]
    return rows


def total(row):
    """RMSE θ1 + θ2 of a row, rad."""
    return row["rmse_rad"][0] + row["rmse_rad"][1]


def per_trial(row):
    """{trial: RMSE θ1 + θ2} of a row."""
    return {t: e[0] + e[1] for t, e in row["per_trial_rmse_rad"]}


# Per-trial differences below this are ties (rad): far below what a girdle angle can be
# measured to, and e.g. the filter's whole effect here (1e-6 rad).
TIE_RAD = 1e-3


def beats(b, a):
    """(trials where row b is lower than row a by more than TIE_RAD, trials compared)."""
    pa, pb = per_trial(a), per_trial(b)
    shared = [t for t in pa if t in pb]
    return sum(pb[t] < pa[t] - TIE_RAD for t in shared), len(shared)


def verdict(options):
    """options: {name: {subject: row}} -> (options that hold on both subjects, why not for
    the others). An option is beaten on a subject when another usable option has the lower
    RMSE θ1 + θ2 on at least 80 % of the same test trials (paired: 4 of 5 here); it holds
    when it is available and unbeaten on both subjects."""
    holds, why = [], {}
    for n, o in options.items():
        reasons = []
        for s in SUBJECTS:
            if o.get(s) is None:
                reasons.append(f"not available for {s}")
                continue
            for m, p in options.items():
                if m == n or p.get(s) is None:
                    continue
                k, of = beats(p[s], o[s])
                if of and k >= 0.8 * of:
                    reasons.append(f"beaten on {s} by {m} ({k}/{of} trials)")
        if reasons:
            why[n] = reasons
        else:
            holds.append(n)
    return holds, why


def cell(row):
    if row is None:
        return "—"
    rng = []
    for k in range(2):
        v = [e[k] for _, e in row["per_trial_rmse_rad"]]
        rng.append(f"{min(v):.3f}–{max(v):.3f}")
    spread = f" (trials {rng[0]} / {rng[1]})" if len(row["per_trial_rmse_rad"]) > 1 else ""
    return f"{row['rmse_rad'][0]:.3f} / {row['rmse_rad'][1]:.3f}{spread}"


def table(title, header, rows):
    print(f"\n**{title}**\n")
    print("| " + " | ".join(header) + " |")
    print("|" + "---|" * len(header))
    for r in rows:
        print("| " + " | ".join(r) + " |")


def decide(title, options):
    holds, why = verdict(options)
    table(title, ["option"] + [f"{s}: MLS-SVR RMSE θ1 / θ2 (rad)" for s in SUBJECTS],
          [[n] + [cell(o.get(s)) for s in SUBJECTS] for n, o in options.items()])
    print()
    print("verdict: " + (f"holds on both subjects: {', '.join(holds)}" if holds
                         else "no option holds on both subjects: the demo shows them side by side"))
    for n, r in why.items():
        print(f"- {n}: {'; '.join(r)}")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--full", action="store_true", help="the toolbox grid (default: --quick)")
    ap.add_argument("--freexo", default=os.path.join(ROOT, "target/release/freexo"))
    ap.add_argument("--keep", metavar="DIR", help="keep each run's output under DIR")
    a = ap.parse_args()
    quick = not a.full
    runs = {
        "base": [],
        "rest q 0.02": ["--rest-quantile", "0.02"],
        "rest q 0.10": ["--rest-quantile", "0.10"],
        "rest q 0.25": ["--rest-quantile", "0.25"],
        "no filter": ["--no-filter"],
        "gh acromion": ["--gh", "acromion"],
    }
    docs = {}
    with tempfile.TemporaryDirectory() as tmp:
        where = a.keep or tmp
        for name, extra in runs.items():
            docs[name] = run(a.freexo, os.path.join(where, name.replace(" ", "_")), quick, extra)
            print(f"ran: {name}", file=sys.stderr)
    base = docs["base"]["settings"]
    print(f"grid: {base['grid_points']} points, max samples {base['max_samples']}; "
          f"cross-session pooled over the second session's trials; spread = per-trial RMSE "
          f"min–max over those trials")

    decide("Offset remedy (cross-session, pooled)",
           {r: {s: pooled(docs["base"], r, s) for s in SUBJECTS} for r in USABLE_REMEDIES})
    table("Offset remedy, oracle bound (centre) and polynomial, for reference",
          ["row"] + SUBJECTS,
          [["centre, MLS-SVR"] + [cell(pooled(docs["base"], "centre", s)) for s in SUBJECTS]]
          + [[f"{r}, polynomial"] + [cell(pooled(docs["base"], r, s, "polynomial"))
                                      for s in SUBJECTS] for r in USABLE_REMEDIES])
    table("Offset remedy, leave-one-subject-out on touch head (MLS-SVR)",
          ["remedy"] + SUBJECTS,
          [[r] + [cell(loso(docs["base"], r, s)) for s in SUBJECTS]
           for r in ["none", "rest", "centre"]])
    decide("Rest-posture definition (the rest remedy: the quantile of φpo counted as rest; "
           "static: the recorded static trial)",
           {"q 0.02": {s: pooled(docs["rest q 0.02"], "rest", s) for s in SUBJECTS},
            "q 0.05": {s: pooled(docs["base"], "rest", s) for s in SUBJECTS},
            "q 0.10": {s: pooled(docs["rest q 0.10"], "rest", s) for s in SUBJECTS},
            "q 0.25": {s: pooled(docs["rest q 0.25"], "rest", s) for s in SUBJECTS},
            "static trial": {s: pooled(docs["base"], "static", s) for s in SUBJECTS}})
    decide("Filter (zero-phase 15 Hz low-pass of the predictions before scoring; offsets none)",
           {"15 Hz": {s: pooled(docs["base"], "none", s) for s in SUBJECTS},
            "none": {s: pooled(docs["no filter"], "none", s) for s in SUBJECTS}})
    decide("GH method × offset remedy (cross-session, pooled)",
           {f"{gh}, {r}": {s: pooled(docs[run_name], r, s) for s in SUBJECTS}
            for gh, run_name in [("pivot-scapula", "base"), ("acromion", "gh acromion")]
            for r in USABLE_REMEDIES})
    table("GH method × offset remedy, leave-one-subject-out on touch head (MLS-SVR)",
          ["option"] + SUBJECTS,
          [[f"{gh}, {r}"] + [cell(loso(docs[run_name], r, s)) for s in SUBJECTS]
           for gh, run_name in [("pivot-scapula", "base"), ("acromion", "gh acromion")]
           for r in ["none", "rest"]])
    # MLS-SVR against the polynomial, the paper's comparison, on the base settings
    b = docs["base"]
    rows = []

    def versus(label, m, p):
        if m is None or p is None:
            return
        k, n = beats(m, p)
        rows.append([label, cell(m), cell(p), f"{k}/{n}" if n > 1 else
                     ("MLS-SVR" if total(m) < total(p) else "polynomial")])

    for s in SUBJECTS:
        for r in within(b, s):
            poly = next(x for x in b["within"] if x["protocol"] == r["protocol"]
                        and x["model"] == "polynomial")
            versus(f"{r['protocol']}, touch head", r, poly)
    for rem in USABLE_REMEDIES + ["centre"]:
        for s in SUBJECTS:
            versus(f"cross {s}, offsets {rem}, all trials", pooled(b, rem, s),
                   pooled(b, rem, s, "polynomial"))
    for rem in ["none", "rest", "centre"]:
        for s in SUBJECTS:
            versus(f"leave-one-subject-out → {s}, offsets {rem}, touch head", loso(b, rem, s),
                   loso(b, rem, s, model="polynomial"))
    table("MLS-SVR against the polynomial (RMSE θ1 / θ2, rad; the paper: MLS-SVR 0.0201 / "
          "0.0125, polynomial 0.0242 / 0.0237 on touch head)",
          ["protocol", "MLS-SVR", "polynomial", "trials where MLS-SVR is lower (θ1 + θ2, by > 1 mrad)"], rows)

    rows = []
    for name in ["base", "gh acromion"]:
        for s in SUBJECTS:
            for r in within(docs[name], s):
                rows.append([name, r["protocol"], cell(r)])
    table("Within-session, touch head (MLS-SVR), per GH method", ["GH", "protocol", "RMSE θ1 / θ2"],
          rows)


if __name__ == "__main__":
    main()
