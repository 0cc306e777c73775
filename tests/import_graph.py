"""The project's import graph as grimp sees it: every import, function-level ones included,
``if TYPE_CHECKING:`` blocks left out.  ``python -m tests.import_graph`` prints the module count,
the edge count and every cycle (strongly connected component of more than one module)."""

from __future__ import annotations

import sys

import grimp

PACKAGES = ("prism_plan", "planners", "worldmodels")


def build() -> grimp.ImportGraph:
    return grimp.build_graph(*PACKAGES, exclude_type_checking_imports=True, cache_dir=None)


def edges(graph: grimp.ImportGraph) -> dict[str, set[str]]:
    return {m: set(graph.find_modules_directly_imported_by(m)) & graph.modules for m in graph.modules}


def cycles(graph: grimp.ImportGraph) -> list[list[str]]:
    """Strongly connected components of more than one module (Tarjan, iterative)."""
    out_edges = edges(graph)
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    found: list[list[str]] = []
    counter = 0
    for root in sorted(out_edges):
        if root in index:
            continue
        work = [(root, iter(sorted(out_edges[root])))]
        index[root] = low[root] = counter
        counter += 1
        stack.append(root)
        on.add(root)
        while work:
            v, it = work[-1]
            advanced = False
            for w in it:
                if w not in index:
                    index[w] = low[w] = counter
                    counter += 1
                    stack.append(w)
                    on.add(w)
                    work.append((w, iter(sorted(out_edges[w]))))
                    advanced = True
                    break
                if w in on:
                    low[v] = min(low[v], index[w])
            if advanced:
                continue
            work.pop()
            if work:
                low[work[-1][0]] = min(low[work[-1][0]], low[v])
            if low[v] == index[v]:
                comp = []
                while True:
                    w = stack.pop()
                    on.discard(w)
                    comp.append(w)
                    if w == v:
                        break
                if len(comp) > 1:
                    found.append(sorted(comp))
    return found


def main() -> None:
    graph = build()
    e = edges(graph)
    print(f"modules {len(graph.modules)}, edges {sum(len(v) for v in e.values())}")
    for comp in cycles(graph):
        print("cycle:", ", ".join(comp))
    sys.exit(1 if cycles(graph) else 0)


if __name__ == "__main__":
    main()
