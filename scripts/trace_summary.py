#!/usr/bin/env python
"""Summarise a Chrome trace (scripts/bench_latency.py --trace): per busy thread, the time of its top-level
tasks and of every event by name (GPU process: CrGpuMain's "WebGL" is SwiftShader drawing; renderer:
"GLES2::ReadPixels" is the page waiting for it, "HandlePostMessage" the websocket worker's batches,
"ImageDecodeTask" the side-panel images), then the JS CPU profile by function (self time).

    python scripts/trace_summary.py trace.json [presses]
"""
import json
import sys
from collections import Counter, defaultdict


def main():
    ev = json.load(open(sys.argv[1]))["traceEvents"]
    presses = int(sys.argv[2]) if len(sys.argv) > 2 else 10
    names = {}
    for e in ev:
        if e.get("ph") == "M" and e.get("name") == "thread_name":
            names[(e["pid"], e["tid"])] = e["args"]["name"]
    # complete events and B/E pairs
    by = defaultdict(list)
    stacks = defaultdict(list)
    for e in ev:
        ph = e.get("ph")
        k = (e["pid"], e.get("tid"))
        if ph == "X" and "dur" in e:
            by[k].append((e["ts"], e["ts"] + e["dur"], e["name"], e.get("args", {})))
        elif ph == "B":
            stacks[k].append(e)
        elif ph == "E" and stacks[k]:
            b = stacks[k].pop()
            by[k].append((b["ts"], e["ts"], b["name"], b.get("args", {})))
    for k, lst in by.items():
        lst.sort(key=lambda x: (x[0], -x[1]))
        tot = Counter(); cnt = Counter(); top = Counter()
        end = -1
        for s, f, n, a in lst:
            tot[n] += f - s; cnt[n] += 1
            if s >= end:
                top[n] += f - s; end = f
        busy = sum(top.values())
        if busy < 50000:
            continue
        print(f"== {names.get(k, k)} pid {k[0]}: top-level busy {busy/1e3:.0f} ms ({busy/1e3/presses:.0f} ms/press)")
        for n, d in top.most_common(8):
            print(f"   top {n:40s} {d/1e3:8.1f} ms  n={cnt[n]}")
        for n, d in tot.most_common(25):
            print(f"   all {n:40s} {d/1e3:8.1f} ms  n={cnt[n]}")
    # JS profile
    nodes = {}; samples = Counter(); deltas = []
    for e in ev:
        if e.get("name") == "ProfileChunk":
            d = e["args"]["data"]
            cp = d.get("cpuProfile", {})
            for nd in cp.get("nodes", []):
                cf = nd["callFrame"]
                nodes[(e["id"], nd["id"])] = (cf.get("functionName") or "(anon)", cf.get("url", "").split("/")[-1], cf.get("lineNumber"), nd.get("parent"))
            ss = cp.get("samples", []); tds = d.get("timeDeltas", [])
            for s, t in zip(ss, tds):
                samples[(e["id"], s)] += t
    if samples:
        self_t = Counter()
        for (pid, nid), t in samples.items():
            n = nodes.get((pid, nid))
            if n: self_t[n[:3]] += t
        tot = sum(self_t.values())
        print(f"== JS samples total {tot/1e3:.0f} ms")
        for n, t in self_t.most_common(40):
            print(f"   {t/1e3:8.1f} ms  {n}")


if __name__ == "__main__":
    main()
