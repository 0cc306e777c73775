"""The transfer table's heat map (numbers in the cells) and its small HTML page.

Rows are checkpoint selections, columns the test worlds; a cell's colour is the
learned condition's paired mean-steps difference as a share of the best
no-learning condition's mean steps (green: fewer steps than without learning).
A selection trained on the column's family is the table's diagonal, outlined.
"""

from __future__ import annotations

import html
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

#: The page's files in the transfer folder.
TRANSFER_PNG, TRANSFER_HTML = "transfer.png", "transfer.html"


def _pct(x: float | None) -> str:
    return "–" if x is None else f"{100 * x:+.1f} %"


def heat_map(table: Any, path: Path) -> Path:
    """OUT/transfer.png: relative mean steps per cell, its 95 % interval and both success rates."""
    rows, cols = table.meta["selections"], table.meta["tests"]
    values = np.full((len(rows), len(cols)), np.nan)
    for c in table.cells:
        values[rows.index(c["selection"]), cols.index(c["test"])] = 100 * c["relative"]
    fig = Figure(figsize=(max(6.5, 2.0 + 2.1 * len(cols)), 1.6 + 1.0 * len(rows)), dpi=110)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(1, 1, 1)
    # Colour saturates at +-30 %, so a 5 % effect still shows beside a 170 % loss (the numbers are exact).
    span = min(30.0, max(5.0, float(np.nanmax(np.abs(values))) if np.isfinite(values).any() else 5.0))
    image = ax.imshow(values, cmap="RdYlGn_r", vmin=-span, vmax=span, aspect="auto")
    for c in table.cells:
        i, j = rows.index(c["selection"]), cols.index(c["test"])
        lo, hi = c["relative_ci95"]
        interval = "" if lo is None else f"[{100 * lo:+.1f}, {100 * hi:+.1f}]"
        ax.text(j, i, f"{_pct(c['relative'])}\n{interval}\nsuccess {c['learned_success']:.0f} / "
                f"{c['baseline_success']:.0f} %", ha="center", va="center", fontsize=8,
                color="white" if abs(100 * c["relative"]) > 0.7 * span else "black")
        if c["in_distribution"]:
            ax.add_patch(_outline(j, i))
    ax.set_xticks(range(len(cols)), cols, fontsize=9)
    ax.set_yticks(range(len(rows)), rows, fontsize=9)
    ax.set_xlabel("test worlds")
    ax.set_ylabel("U-Net checkpoints")
    fig.colorbar(image, ax=ax, label="steps vs no-learning (%)")
    ax.set_title("Learned minus best no-learning mean steps (paired, 95 % interval)\n"
                 "success: learned / no-learning; outlined: in distribution", fontsize=9)
    fig.tight_layout()
    fig.savefig(path)
    return path


def _outline(x: int, y: int) -> Any:
    from matplotlib.patches import Rectangle

    return Rectangle((x - 0.5, y - 0.5), 1, 1, fill=False, linewidth=2.5, edgecolor="black")


def page(table: Any) -> str:
    """OUT/transfer.html: the heat map, then one table row per cell with every number."""
    e = html.escape
    rows = []
    for c in table.cells:
        lo, hi = c["relative_ci95"]
        dlo, dhi = c["difference_ci95"]
        p = c.get("wilcoxon_p")
        rows.append(
            f"<tr><td>{e(c['selection'])}</td><td>{e(c['test'])}</td><td>{'yes' if c['in_distribution'] else 'no'}</td>"
            f"<td><code>{e(c['learned'])}</code></td><td><code>{e(c['baseline'])}</code></td><td>{c['pairs']}</td>"
            f"<td>{c['learned_steps']:.2f}</td><td>{c['baseline_steps']:.2f}</td>"
            f"<td>{c['difference']:+.2f} [{'–' if dlo is None else f'{dlo:+.2f}'}, {'–' if dhi is None else f'{dhi:+.2f}'}]</td>"
            f"<td>{_pct(c['relative'])} [{_pct(lo)}, {_pct(hi)}]</td>"
            f"<td>{c['learned_success']:.1f}</td><td>{c['baseline_success']:.1f}</td>"
            f"<td>{'–' if p is None else f'{p:.3g}'}</td><td>{e(c['trained_on'])}</td></tr>")
    meta = table.meta
    return f"""<!doctype html>
<html lang="en"><head><meta charset="utf-8"><title>prism-plan transfer table</title>
<style>body{{font-family:sans-serif;margin:2em;max-width:1300px}}table{{border-collapse:collapse;font-size:13px}}
td,th{{border:1px solid #ccc;padding:3px 6px;text-align:right}}td:first-child,td:nth-child(2),td:last-child{{text-align:left}}
img{{max-width:100%}}</style></head><body>
<h1>Transfer table</h1>
<p>Each cell: the U-Net checkpoints of the row (world model <code>unet</code> with the best rule of
{", ".join(f"<code>{e(r)}</code>" for r in meta["rules"])}) against the best no-learning condition
({", ".join(f"<code>{e(b)}</code>" for b in meta["baseline_conditions"])}; best = lowest mean steps) on the same
episodes of the column's test worlds, paired. Mean steps count a failure as its step cap. The interval is the
world-clustered 95 % interval of the paired difference; as a share it is divided by the baseline's mean
(held fixed). Both conditions are chosen on the episodes they are scored on. An outlined cell is in distribution
(the checkpoint was trained on that family at that size).
Profile <code>{e(meta["profile"])}</code>, size {meta["size"]}, goal {"given" if meta["goal_known"] else "to find"};
{meta["wall_time_s"] / 60:.1f} min this session.</p>
<img src="transfer.png" alt="transfer heat map">
<table><thead><tr><th>checkpoints</th><th>test</th><th>in distribution</th><th>learned</th><th>best no-learning</th>
<th>pairs</th><th>learned steps</th><th>baseline steps</th><th>difference [95 %]</th><th>relative [95 %]</th>
<th>learned success %</th><th>baseline success %</th><th>Wilcoxon p</th><th>trained on</th></tr></thead>
<tbody>{"".join(rows)}</tbody></table>
</body></html>
"""


def write_outputs(out: Path, table: Any) -> None:
    """OUT/transfer.png and OUT/transfer.html."""
    heat_map(table, out / TRANSFER_PNG)
    (out / TRANSFER_HTML).write_text(page(table), encoding="utf-8")
