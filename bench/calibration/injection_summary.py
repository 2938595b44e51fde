"""One table row per saved output of injection.py: the overrides, breakdown, last break, broken
beams, ramp shape p(400 s) / p(800 s) (0.5 for a linear ramp), lost rate at 700 s, and at the
end p, q_lost / q, V and the Eq. (15) efficiency.

usage: python injection.py '{...}' > run1.txt; ...; python injection_summary.py run1.txt run2.txt
"""
import json
import re
import sys

ROW = re.compile(r"t\s+([\d.]+) p\s+([-\d.]+) V\s+([-\d.]+) Vlost\s+([-\d.]+) ql/q\s+([-\d.]+)")

for path in sys.argv[1:]:
    lines = open(path).read().splitlines()
    if not lines:
        continue
    text = "\n".join(lines)
    head = lines[0]
    overrides = json.loads(head[:head.index("}") + 1])
    totals = dict(re.findall(r"(broken|V|V_lost|q_lost/q|p_end) ([-\d.]+)", head))
    breakdown = re.search(r"breakdown ([\d.]+) s", text)
    efficiency = re.search(r"efficiency ([\d.]+) %", text)
    breaks = re.search(r"break times[^:]*: \[(.*)\]", text).group(1).split(", ")
    history = {int(float(t)): (float(p), float(v), float(lost), float(rate)) for t, p, v, lost, rate in ROW.findall(text)}
    print(f"{json.dumps(overrides)} | breakdown {float(breakdown.group(1)):.0f} s | last break {float(breaks[-1]):.0f} s "
          f"| {totals['broken']} beams | p400/p800 {history[400][0] / history[800][0]:.3f} | q_lost(700 s) {history[700][3]:.2f} q "
          f"| p_end {totals['p_end']} MPa | q_lost {totals['q_lost/q']} q | V {totals['V']} m^3 "
          f"| efficiency {efficiency.group(1) if efficiency else '-'} %")
