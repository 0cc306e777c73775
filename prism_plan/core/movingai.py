"""Reading (and writing) grid maps and scenarios in the MovingAI benchmark format (Sturtevant 2012).

A ``.map`` file::

    type octile
    height H
    width W
    map
    <H rows of W characters>

Characters become this toolkit's tile codes (:mod:`prism_plan.core.tiles`):

=========================  ==============  ===========================================
MovingAI character         tile code       meaning there
=========================  ==============  ===========================================
``.`` ``G``                0 empty         passable terrain
``@`` ``O``                1 wall          out of bounds
``T``                      1 wall          trees (impassable)
``W``                      1 wall          water (not passable from terrain)
``S``                      2 slippery      swamp (passable; costs the slippery cost)
=========================  ==============  ===========================================

MovingAI's own optimal lengths treat ``S`` like ``.``; with the paper's
slippery cost 3.0 an ``S`` cell costs more here (give ``slippery = 1.0`` to
reproduce their lengths on such maps).

A ``.scen`` file starts with ``version 1`` (or ``version 1.0``); every other
line is ``bucket  map  width  height  start_x  start_y  goal_x  goal_y  optimal``,
separated by tabs or spaces, x the column and y the row.  Tolerated, as real
files have them: a map name with folders in front (resolved by its base name
beside the ``.scen``), blank lines and free text after the last scenario line,
CRLF line ends.  Everything else that is wrong raises :class:`MapFormatError`
with one line naming the file and the line: a wrong header, dimensions that
disagree with the rows, an unknown character, a scenario outside its map or
on a wall.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from prism_plan.errors import UserError
from prism_plan.core.tiles import EMPTY, SLIPPERY, WALL, Cell

#: MovingAI character -> tile code (see the module doc).
CHAR_CODES: dict[str, int] = {".": EMPTY, "G": EMPTY, "@": WALL, "O": WALL, "T": WALL, "W": WALL,
                              "S": SLIPPERY}
#: Tile code -> the character :func:`write_map` writes.
CODE_CHARS: dict[int, str] = {EMPTY: ".", WALL: "@", SLIPPERY: "S"}


class MapFormatError(UserError):
    """A map or scenario file that does not follow the MovingAI format; says file and line."""


#: At most this many characters of a file's text are quoted in an error.
EXCERPT_CHARS = 40


def _excerpt(text: str) -> str:
    """``text`` quoted for a one-line error: escaped to printable ASCII and cut to about
    :data:`EXCERPT_CHARS` characters (a binary file's first "line" can be thousands of bytes)."""
    out, size = [], 0
    for ch in text:
        piece = ch if ch.isascii() and ch.isprintable() else ch.encode("unicode_escape").decode("ascii")
        if size + len(piece) > EXCERPT_CHARS:
            return "'" + "".join(out) + f"'... ({len(text)} characters)"
        out.append(piece)
        size += len(piece)
    return "'" + "".join(out) + "'"


@dataclass(frozen=True)
class Scenario:
    """One MovingAI query: ``start`` and ``goal`` as ``(row, col)``; ``optimal`` its shortest length."""

    bucket: int
    map: str
    width: int
    height: int
    start: Cell
    goal: Cell
    optimal: float


def _lines(path: Path) -> list[str]:
    try:
        text = path.read_text(encoding="utf-8", errors="replace")
    except FileNotFoundError:
        raise MapFormatError(f"{path}: no such file") from None
    except OSError as exc:
        raise MapFormatError(f"{path}: cannot be read ({exc.strerror or exc})") from None
    return [line.rstrip("\r") for line in text.split("\n")]


def _header_value(path: Path, lines: list[str], index: int, key: str) -> int:
    line = lines[index] if index < len(lines) else ""
    parts = line.split()
    if len(parts) != 2 or parts[0] != key:
        raise MapFormatError(f"{path}:{index + 1}: expected '{key} <number>', got {_excerpt(line)}")
    try:
        value = int(parts[1])
    except ValueError:
        raise MapFormatError(f"{path}:{index + 1}: {key} must be a whole number, got {_excerpt(parts[1])}") from None
    if value < 1:
        raise MapFormatError(f"{path}:{index + 1}: {key} must be at least 1, got {value}")
    return value


def read_map(path: str | Path) -> np.ndarray:
    """The H×W tile-code array of a MovingAI ``.map`` file (see the module doc for the mapping)."""
    path = Path(path)
    lines = _lines(path)
    first = lines[0].split() if lines else []
    if first[:1] != ["type"] or len(first) != 2:
        raise MapFormatError(f"{path}:1: expected 'type octile', got {_excerpt(lines[0] if lines else '')}")
    height = _header_value(path, lines, 1, "height")
    width = _header_value(path, lines, 2, "width")
    if len(lines) < 4 or lines[3].strip() != "map":
        raise MapFormatError(f"{path}:4: expected 'map', got {_excerpt(lines[3] if len(lines) > 3 else '')}")
    rows = lines[4:]
    while rows and not rows[-1].strip():
        rows.pop()  # a trailing newline (or several)
    if len(rows) != height:
        raise MapFormatError(f"{path}:{4 + min(len(rows), height) + 1}: the header says height {height} "
                             f"but the map has {len(rows)} rows")
    tiles = np.empty((height, width), dtype=np.int64)
    for r, row in enumerate(rows):
        if len(row) != width:
            raise MapFormatError(f"{path}:{r + 5}: row {r} has {len(row)} characters, the header says "
                                 f"width {width}")
        for c, ch in enumerate(row):
            code = CHAR_CODES.get(ch)
            if code is None:
                known = " ".join(CHAR_CODES)
                raise MapFormatError(f"{path}:{r + 5}: unknown map character {_excerpt(ch)} in column {c} "
                                     f"(known: {known})")
            tiles[r, c] = code
    return tiles


def write_map(path: str | Path, tiles: np.ndarray) -> None:
    """Write tile codes as a MovingAI ``.map`` (empty ``.``, wall ``@``, slippery ``S``; goals as empty)."""
    tiles = np.asarray(tiles)
    chars = {**CODE_CHARS, 3: "."}
    rows = ["".join(chars[int(v)] for v in row) for row in tiles]
    Path(path).write_text(f"type octile\nheight {tiles.shape[0]}\nwidth {tiles.shape[1]}\nmap\n"
                          + "\n".join(rows) + "\n", encoding="utf-8")


def _scenario(path: Path, number: int, parts: list[str]) -> Scenario:
    try:
        bucket, width, height, sx, sy, gx, gy = (int(parts[i]) for i in (0, 2, 3, 4, 5, 6, 7))
        optimal = float(parts[8])
    except ValueError:
        raise MapFormatError(f"{path}:{number}: expected 'bucket map width height start_x start_y goal_x "
                             f"goal_y optimal' with whole numbers and a length, got {_excerpt(' '.join(parts))}") from None
    return Scenario(bucket, parts[1], width, height, (sy, sx), (gy, gx), optimal)


def _looks_like_scenario(parts: list[str]) -> bool:
    return len(parts) == 9 and parts[0].lstrip("-").isdigit()


def numbered_scenarios(path: str | Path) -> list[tuple[int, Scenario]]:
    """Every scenario of a ``.scen`` file with its line number, not checked against any map."""
    path = Path(path)
    lines = _lines(path)
    head = lines[0].split() if lines else []
    if len(head) != 2 or head[0] != "version" or head[1] not in ("1", "1.0"):
        raise MapFormatError(f"{path}:1: expected 'version 1', got {_excerpt(lines[0] if lines else '')}")
    scenarios: list[tuple[int, Scenario]] = []
    body = [(number, line.split()) for number, line in enumerate(lines[1:], start=2)]
    for i, (number, parts) in enumerate(body):
        if not parts:
            continue
        if not _looks_like_scenario(parts):
            trailing = scenarios and not any(_looks_like_scenario(p) for _, p in body[i + 1:])
            if trailing:
                break  # free text after the last scenario line
            raise MapFormatError(f"{path}:{number}: expected 9 fields 'bucket map width height start_x "
                                 f"start_y goal_x goal_y optimal', got {_excerpt(' '.join(parts))}")
        scenarios.append((number, _scenario(path, number, parts)))
    return scenarios


def read_scenarios(path: str | Path, *, check_maps: bool = True) -> list[Scenario]:
    """Every scenario of a MovingAI ``.scen`` file, in file order.

    With ``check_maps`` (the default) each scenario's map is read (the name as
    written, else its base name beside the ``.scen``) and the scenario checked
    against it: the dimensions match, start and goal inside and not on a wall.
    """
    path = Path(path)
    scenarios = numbered_scenarios(path)
    if check_maps:
        maps: dict[str, np.ndarray] = {}
        for number, sc in scenarios:
            if sc.map not in maps:
                maps[sc.map] = read_map(resolve_map(path, sc.map, number))
            check_scenario(path, number, sc, maps[sc.map], repr(sc.map))
    return [sc for _, sc in scenarios]


def resolve_map(scen_path: str | Path, name: str, number: int | None = None) -> Path:
    """The map file a scenario names: as written (relative to the ``.scen``'s folder), else its base name there."""
    scen_path = Path(scen_path)
    for candidate in (scen_path.parent / name, scen_path.parent / Path(name.replace("\\", "/")).name):
        if candidate.is_file():
            return candidate
    where = f":{number}" if number is not None else ""
    raise MapFormatError(f"{scen_path}{where}: map {name!r} not found beside the scenario file "
                         f"(looked for {Path(name.replace(chr(92), '/')).name!r} in {scen_path.parent})")


def check_scenario(path: Path, number: int, sc: Scenario, tiles: np.ndarray, label: str) -> None:
    """Raise :class:`MapFormatError` (file and line) unless ``sc`` fits ``tiles`` (the map ``label``)."""
    h, w = tiles.shape
    if (sc.height, sc.width) != (h, w):
        raise MapFormatError(f"{path}:{number}: scenario says {sc.width}x{sc.height} (width x height) but "
                             f"map {label} is {w}x{h}")
    for what, (r, c) in (("start", sc.start), ("goal", sc.goal)):
        if not (0 <= r < h and 0 <= c < w):
            raise MapFormatError(f"{path}:{number}: {what} (x={c}, y={r}) is outside the {w}x{h} map")
        if tiles[r, c] == WALL:
            raise MapFormatError(f"{path}:{number}: {what} (x={c}, y={r}) is on a wall")
