# A two-modality dataset for tests/cli/imitate_cli_test.sh: a planar hand path
# ("hand", 15 Hz, hand_x/y/z in m) and an exactly known linear map of it
# ("joints", 100 Hz, joint_1..3 in deg) for the gestures circle, line and wave,
# 4 subjects each at different speeds and timings, with a little noise.
# Usage: imitate_dataset.py OUT [--no-class] [--one-stream] [--without GESTURE]
import json, math, os, sys, random
out = sys.argv[1]; no_class = "--no-class" in sys.argv; one = "--one-stream" in sys.argv
without = sys.argv[sys.argv.index("--without") + 1] if "--without" in sys.argv else None
os.makedirs(out, exist_ok=True)
rng = random.Random(7)
def hand(g, s):
    if g == "circle": return (0.1*math.cos(2*math.pi*s), 0.1*math.sin(2*math.pi*s), 0.0)
    if g == "line": return (0.2*s, 0.1*s, 0.0)
    return (0.05*math.sin(6*math.pi*s), 0.02*s, 0.0)
M = [[300, 50, 10], [-40, 250, 20], [30, 60, 200]]
streams = [{"name": "hand", "rate_hz": 15.0, "channels": [{"name": "hand_" + c, "unit": "m"} for c in "xyz"]}]
if not one:
    streams.append({"name": "joints", "rate_hz": 100.0, "channels": [{"name": "joint_%d" % k, "unit": "deg"} for k in (1, 2, 3)]})
demos = []
for g in ("circle", "line", "wave"):
    if g == without: continue
    for subj in range(4):
        a = 0.3 * (rng.random() * 2 - 1); dur = 2.0 + 0.3 * subj
        ph = lambda u: u + a * u * (1 - u)
        did = "%s_s%d" % (g, subj)
        files = {}
        n = int(dur * 15) + 1
        with open(os.path.join(out, did + ".hand.csv"), "w") as f:
            f.write("hand_x,hand_y,hand_z\n")
            for t in range(n):
                p = hand(g, ph(t / (n - 1)))
                f.write(",".join("%.6f" % (1.0 + p[c] + 0.002 * (rng.random() * 2 - 1)) for c in range(3)) + "\n")
        files["hand"] = did + ".hand.csv"
        if not one:
            n = int(dur * 100) + 1
            with open(os.path.join(out, did + ".joints.csv"), "w") as f:
                f.write("joint_1,joint_2,joint_3\n")
                for t in range(n):
                    p = hand(g, ph(t / (n - 1)))
                    q = [sum(M[r][c] * p[c] for c in range(3)) for r in range(3)]
                    f.write(",".join("%.4f" % (20 + q[r] + 0.3 * (rng.random() * 2 - 1)) for r in range(3)) + "\n")
            files["joints"] = did + ".joints.csv"
        d = {"id": did, "subject": "s%d" % subj, "streams": files}
        if not no_class: d["metadata"] = {"class": g}
        demos.append(d)
json.dump({"format": "apprentice-dataset", "version": 1, "name": "two-modalities", "streams": streams, "demonstrations": demos}, open(os.path.join(out, "dataset.json"), "w"), indent=1)
