"""A question's write-up: ``test_cases/QUESTION/README.md``, the text students work from.

The file is Markdown in a small subset (see "Writing a question's write-up" in
docs/instructors.md) with a few parts the tools read:

- the first line ``# QUESTION: TITLE (N points)``: the question, its title and points,
  which ``verify`` compares with ``question.json``;
- the sections ``SECTIONS`` as ``##`` headings, in any order;
- fenced blocks whose info string is ``sh``: one command a line, which ``verify`` runs;
- fenced blocks whose info string is ``picture``: a command that saves a picture (first
  line) and its caption (the other lines); the handout runs it with the reference and
  shows the picture, a report shows the command;
- any "N point(s)" in the text, which must be the question's points or a test's share.

Stdlib only: ``python autograder.py --about q6`` reads it before anything is installed.
"""

from __future__ import annotations

import html
import os
import re
from dataclasses import dataclass, field

FILE = "README.md"
SECTIONS = ("What to write", "Run it and watch", "How it is graded", "Common mistakes")
COMMAND_BLOCKS = ("sh", "picture")

_HEADLINE = re.compile(r"^# (?P<qid>\S+): (?P<title>.+) \((?P<points>\d+(?:\.\d+)?) points?\)$")
_STATED_POINTS = re.compile(r"(?<![\w.])(\d+(?:\.\d+)?) points?\b")
_FENCE = re.compile(r"^```(\w*)\s*$")
_BULLET = re.compile(r"^- ")
_NUMBERED = re.compile(r"^\d+\. ")
_UNSUPPORTED = (
    (re.compile(r"^\s*\|"), "a table"),
    (re.compile(r"^\s*>"), "a block quote"),
    (re.compile(r"^\s*<"), "raw HTML"),
    (re.compile(r"!\["), "an image (use a picture block)"),
    (re.compile(r"^\s+[-*] |^\s+\d+\. "), "a nested list"),
    (re.compile(r"^(\* |\+ )"), "a list marked with * or + (use -)"),
    (re.compile(r"^(=+|-{2,})\s*$"), "an underlined heading (use #)"),
)


@dataclass
class Block:
    """One block of the text: ``heading`` (level in ``info``), ``paragraph``, ``list`` or
    ``numbered`` (``lines`` are the items), ``code`` (``info`` is the fence's)."""

    kind: str
    lines: list[str]
    info: str = ""
    line: int = 0  # where it starts in the file, from 1


@dataclass
class Command:
    """A command line shown by a write-up: in an ``sh`` block or a ``picture`` block."""

    line: str
    block: str  # "sh" or "picture"
    caption: str = ""
    number: int = 0  # its line in the file


@dataclass
class Writeup:
    qid: str
    title: str
    points: float
    blocks: list[Block]
    path: str = ""
    text: str = ""
    problems: list[str] = field(default_factory=list)  # what the parser could not accept

    @property
    def commands(self) -> list[Command]:
        found = []
        for block in self.blocks:
            if block.kind != "code" or block.info not in COMMAND_BLOCKS:
                continue
            if block.info == "picture":
                if block.lines:
                    caption = " ".join(line.strip() for line in block.lines[1:])
                    found.append(
                        Command(block.lines[0].strip(), "picture", caption, block.line + 1)
                    )
                continue
            for offset, line in enumerate(block.lines, start=1):
                if line.strip() and not line.lstrip().startswith("#"):
                    found.append(Command(line.strip(), "sh", number=block.line + offset))
        return found

    @property
    def sections(self) -> list[str]:
        return [" ".join(b.lines) for b in self.blocks if b.kind == "heading" and b.info == "2"]


def path_of(test_dir: str, qid: str) -> str:
    return os.path.join(test_dir, qid, FILE)


def load(test_dir: str, qid: str) -> Writeup | None:
    """The write-up of question ``qid``, or None when it has none."""
    path = path_of(test_dir, qid)
    if not os.path.isfile(path):
        return None
    try:
        with open(path, encoding="utf-8") as handle:
            return parse(handle.read(), path)
    except (OSError, UnicodeDecodeError) as error:
        from autograder.errors import GraderError
        from autograder.paths import shown

        raise GraderError(f"cannot read the write-up: {error}", shown(path)) from None


def parse(text: str, path: str = "") -> Writeup:
    lines = text.splitlines()
    problems = []
    match = _HEADLINE.match(lines[0].strip()) if lines else None
    if match is None:
        problems.append(
            f"line 1 must be the headline '# QUESTION: TITLE (N points)', not {lines[0][:60]!r}"
            if lines
            else "the file is empty"
        )
        qid, title, points = "", "", float("nan")
    else:
        qid, title, points = match["qid"], match["title"], float(match["points"])
    blocks = _blocks(lines[1:], problems, first=2)
    return Writeup(qid, title, points, blocks, path, text, problems)


def _blocks(lines: list[str], problems: list[str], first: int) -> list[Block]:
    blocks: list[Block] = []
    index = 0
    while index < len(lines):
        line, number = lines[index], index + first
        fence = _FENCE.match(line)
        if fence:
            end = index + 1
            while end < len(lines) and not lines[end].startswith("```"):
                end += 1
            if end == len(lines):
                problems.append(f"line {number}: a code block that is never closed")
            blocks.append(Block("code", lines[index + 1 : end], fence[1], number))
            index = end + 1
            continue
        if not line.strip():
            index += 1
            continue
        for pattern, what in _UNSUPPORTED:
            if pattern.search(line):
                problems.append(f"line {number}: {what}, which write-ups do not use")
        if line.startswith("#"):
            level = len(line) - len(line.lstrip("#"))
            blocks.append(Block("heading", [line[level:].strip()], str(level), number))
            index += 1
            continue
        kind = "list" if _BULLET.match(line) else "numbered" if _NUMBERED.match(line) else ""
        start = index
        items: list[str] = []
        while index < len(lines) and lines[index].strip() and not _FENCE.match(lines[index]):
            current = lines[index]
            if current.startswith("#"):
                break
            marker = _BULLET.match(current) or _NUMBERED.match(current)
            if kind and marker:
                items.append(current[marker.end() :].strip())
            elif items:
                items[-1] += " " + current.strip()
            else:
                items.append(current.strip())
            index += 1
        blocks.append(Block(kind or "paragraph", items, "", start + first))
    return blocks


# -- checks ------------------------------------------------------------------------------
def check(writeup: Writeup, qid: str, title: str, points: float, shares: list[float]) -> list[str]:
    """What is wrong with a write-up for the question ``qid`` (title, points, and the
    points each of its tests is worth): sentences, each naming the line where it can."""
    problems = list(writeup.problems)
    if writeup.qid and writeup.qid != qid:
        problems.append(f"line 1 names {writeup.qid!r}, but the file is {qid}'s")
    if writeup.qid and writeup.title != title:
        problems.append(f"line 1 gives the title {writeup.title!r}, question.json {title!r}")
    if writeup.qid and abs(writeup.points - points) > 1e-9:
        problems.append(
            f"line 1 says {points_text(writeup.points)} points, "
            f"question.json gives {points_text(points)}"
        )
    for section in SECTIONS:
        if section not in writeup.sections:
            problems.append(f"no section '## {section}'")
    allowed = [points, *shares]
    for number, line in enumerate(writeup.text.splitlines()[1:], start=2):
        for stated in _STATED_POINTS.findall(line):
            if not any(abs(float(stated) - value) < 1e-9 for value in allowed):
                problems.append(
                    f"line {number} states {stated} points; the question is worth "
                    f"{points_text(points)}, its tests "
                    + ", ".join(sorted({points_text(s) for s in shares}) or ["nothing"])
                )
    if not writeup.commands:
        problems.append("no command to run (a ```sh block)")
    return problems


def points_text(value: float) -> str:
    return f"{value:g}"


# -- rendering ---------------------------------------------------------------------------
def to_terminal(writeup: Writeup) -> str:
    """The write-up as plain text for a terminal: fences dropped, code indented."""
    out = []
    for block in _with_headline(writeup):
        if block.kind == "heading":
            text = block.lines[0]
            rule = {"1": "=", "2": "-"}.get(block.info)
            out += [text, rule * len(text), ""] if rule else [text, ""]
        elif block.kind == "code" and block.info == "picture":
            caption = " ".join(block.lines[1:]).strip()
            out += [f"    {block.lines[0].strip()}" if block.lines else ""]
            out += [f"  (draws a picture: {caption})" if caption else "  (draws a picture)", ""]
        elif block.kind == "code":
            out += [f"    {line}" for line in block.lines] + [""]
        elif block.kind in ("list", "numbered"):
            for number, item in enumerate(block.lines, start=1):
                mark = "-" if block.kind == "list" else f"{number}."
                out += _wrap(item, f"  {mark} ", " " * (len(mark) + 3))
            out.append("")
        else:
            out += _wrap(" ".join(block.lines), "", "") + [""]
    return "\n".join(out).rstrip() + "\n"


def _wrap(text: str, first: str, rest: str, width: int = 88) -> list[str]:
    import textwrap

    return textwrap.wrap(text, width, initial_indent=first, subsequent_indent=rest) or [first]


def _with_headline(writeup: Writeup) -> list[Block]:
    points = points_text(writeup.points)
    unit = "point" if writeup.points == 1 else "points"
    headline = Block("heading", [f"{writeup.qid}: {writeup.title} ({points} {unit})"], "1")
    return [headline, *writeup.blocks]


def to_html(writeup: Writeup, picture=None, heading_offset: int = 0) -> str:
    """The write-up as an HTML fragment (everything escaped). ``picture(command)`` gives
    the ``src`` of each image a picture block's command drew (data URIs; none: only the
    command is shown)."""
    out = []
    for block in _with_headline(writeup):
        if block.kind == "heading":
            level = min(6, int(block.info) + heading_offset)
            out.append(f"<h{level}>{inline_html(block.lines[0])}</h{level}>")
        elif block.kind == "code" and block.info == "picture":
            command = block.lines[0].strip() if block.lines else ""
            caption = " ".join(block.lines[1:]).strip()
            out.append("<figure class='picture'>")
            for source in picture(command) if picture else ():
                out.append(f"<img src='{html.escape(source)}' alt='{html.escape(caption)}'>")
            out.append(f"<figcaption>{inline_html(caption)}<br><code>{html.escape(command)}</code>")
            out.append("</figcaption></figure>")
        elif block.kind == "code":
            kind = html.escape(block.info or "text")
            body = html.escape("\n".join(block.lines))
            out.append(f"<pre class='{kind}'><code>{body}</code></pre>")
        elif block.kind in ("list", "numbered"):
            tag = "ul" if block.kind == "list" else "ol"
            items = "".join(f"<li>{inline_html(item)}</li>" for item in block.lines)
            out.append(f"<{tag}>{items}</{tag}>")
        else:
            out.append(f"<p>{inline_html(' '.join(block.lines))}</p>")
    return "\n".join(out)


_CODE_SPAN = re.compile(r"`([^`]+)`")
_STRONG = re.compile(r"\*\*(.+?)\*\*")
_LINK = re.compile(r"\[([^\]]+)\]\(([^)\s]+)\)")


def inline_html(text: str) -> str:
    """Code spans, **strong** and [links](url); everything else escaped."""
    pieces = _CODE_SPAN.split(text)
    out = []
    for index, piece in enumerate(pieces):
        if index % 2:
            out.append(f"<code>{html.escape(piece)}</code>")
            continue
        escaped = html.escape(piece)
        escaped = _STRONG.sub(r"<strong>\1</strong>", escaped)
        escaped = _LINK.sub(
            lambda m: (
                f"<a href='{m[2]}'>{m[1]}</a>"
                if m[2].startswith(("http://", "https://", "#"))
                else m[0]
            ),
            escaped,
        )
        out.append(escaped)
    return "".join(out)


def to_markdown(writeup: Writeup, picture=None, heading_offset: int = 0) -> str:
    """The write-up again as Markdown, headings moved down by ``heading_offset`` and each
    picture block shown as its command plus the images at the paths
    ``picture(command)`` gives."""
    out = []
    for block in _with_headline(writeup):
        if block.kind == "heading":
            out += ["#" * (int(block.info) + heading_offset) + " " + block.lines[0], ""]
        elif block.kind == "code" and block.info == "picture":
            command = block.lines[0].strip() if block.lines else ""
            caption = " ".join(block.lines[1:]).strip()
            for target in picture(command) if picture else ():
                out += [f"![{caption}]({target})", ""]
            out += [f"*{caption}* Drawn by:" if caption else "Drawn by:", "", "```sh"]
            out += [command, "```", ""]
        elif block.kind == "code":
            out += [f"```{block.info}", *block.lines, "```", ""]
        elif block.kind in ("list", "numbered"):
            for number, item in enumerate(block.lines, start=1):
                out.append(("- " if block.kind == "list" else f"{number}. ") + item)
            out.append("")
        else:
            out += [" ".join(block.lines), ""]
    return "\n".join(out).rstrip() + "\n"


_QUESTION_ID = re.compile(r"\bq\d+\b")
_OF_THE = re.compile(r"\bof the (\d+(?:\.\d+)?)\b")


def relabel(
    writeup: Writeup, qid: str, title: str, points: float, renumber: dict[str, str]
) -> Writeup:
    """The write-up as a course shows it (``autograder.course``): its headline with the
    course's number, title and points, every stated "N point(s)" scaled to the course's
    points, and every question named by our number (``q6``, also in ``-q q6``) named by
    the course's where ``renumber`` has it."""
    factor = points / writeup.points if writeup.points else 1.0

    def names(text: str) -> str:
        return _QUESTION_ID.sub(lambda m: renumber.get(m[0], m[0]), text)

    def stated(text: str) -> str:
        def scaled(match):
            value = round(float(match[1]) * factor, 2)
            return f"{points_text(value)} point{'' if value == 1 else 's'}"

        text = _STATED_POINTS.sub(scaled, text)
        return _OF_THE.sub(  # "1 point of the 6": the question's points, as the course's
            lambda m: f"of the {points_text(points)}" if float(m[1]) == writeup.points else m[0],
            text,
        )

    blocks = []
    for block in writeup.blocks:
        lines = [names(line) for line in block.lines]
        if block.kind != "code":
            lines = [stated(line) for line in lines]
        blocks.append(Block(block.kind, lines, block.info, block.line))
    return Writeup(qid, title, points, blocks, writeup.path, writeup.text, writeup.problems)


def html_fragments(test_dir: str, qids: list[str]) -> dict:
    """``{question: its write-up as HTML}`` for the questions that have one (a report
    shows each under the question's results). Pictures appear as their commands."""
    from autograder.errors import GraderError

    fragments = {}
    for qid in qids:
        try:
            found = load(test_dir, qid)
        except GraderError:
            continue  # a report is still written; verify names the file
        if found is not None:
            fragments[qid] = to_html(found, heading_offset=2)
    return fragments
