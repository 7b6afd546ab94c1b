"""TeX math in the notebooks' markdown becomes MathML in their HTML (notebooks/mathml.py):
the structure MathML gives each TeX construct (MathML Core: msup is base then script,
mfrac numerator then denominator), code left alone, and TeX that cannot be converted
faithfully kept as its source."""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET

import nbformat
import pytest

from notebooks.execute import to_html
from notebooks.mathml import MathMLExporter, tex_to_mathml

M = "{http://www.w3.org/1998/Math/MathML}"
_MATH = re.compile(r"<math\b.*?</math>", re.DOTALL)


def _markdown(source: str) -> str:
    """``source`` rendered as a markdown cell is (its HTML, without the page around it)."""
    return str(MathMLExporter().markdown2html({}, source))


def _maths(html: str) -> list[ET.Element]:
    return [ET.fromstring(m) for m in _MATH.findall(html)]


def _leaves(el: ET.Element) -> list[tuple[str, str]]:
    """The token elements (mi, mn, mo, mtext) in order, as (name, text)."""
    return [
        (e.tag.removeprefix(M), e.text or "")
        for e in el.iter()
        if e.tag.removeprefix(M) in ("mi", "mn", "mo", "mtext")
    ]


def test_inline_and_display_math() -> None:
    html = _markdown("The time $t_c \\propto v^{-1/5}$, and\n\n$$\n\\frac{4}{3} x^2\n$$\n")
    inline, block = _maths(html)
    assert inline.get("display") == "inline" and block.get("display") == "block"
    sub = inline.find(f".//{M}msub")
    assert sub is not None and _leaves(sub) == [("mi", "t"), ("mi", "c")]
    sup = inline.find(f".//{M}msup")
    assert sup is not None and _leaves(sup) == [
        ("mi", "v"),
        ("mo", "\u2212"),  # minus sign
        ("mn", "1"),
        ("mo", "/"),
        ("mn", "5"),
    ]
    assert ("mo", "\u221d") in _leaves(inline)  # proportional to
    frac = block.find(f".//{M}mfrac")
    assert frac is not None and [_leaves(part) for part in frac] == [[("mn", "4")], [("mn", "3")]]
    assert "$" not in html


def test_other_delimiters_and_equation() -> None:
    # markdown takes \( for an escaped (, so these delimiters are written \\( \\) \\[ \\]
    html = _markdown(r"\\(a\\) and \\[b\\]" + "\n\n" + r"\begin{equation} c = d \end{equation}")
    maths = _maths(html)
    assert [m.get("display") for m in maths] == ["inline", "block", "block"]
    assert _leaves(maths[2]) == [("mi", "c"), ("mo", "="), ("mi", "d")]


def test_special_characters_stay_text() -> None:
    (math,) = _maths(_markdown("$a < b \\& c$"))
    assert _leaves(math) == [("mi", "a"), ("mo", "<"), ("mi", "b"), ("mi", "&"), ("mi", "c")]


@pytest.mark.parametrize(
    "source",
    [
        "`$HOME` and `a $x$ b`",
        "```\necho $$ $x$\n```",
        "    indented $x$",
        "costs \\$5 and \\$6",
    ],
    ids=["code-span", "fenced", "indented", "escaped-dollars"],
)
def test_no_math_in_code_or_escaped_dollars(source: str) -> None:
    html = _markdown(source)
    assert "<math" not in html
    assert "$x$" in html or "$5" in html or "$HOME" in html


@pytest.mark.parametrize(
    "tex",
    [
        r"\frac{1}{",  # latex2mathml raises
        r"x^",
        r"a}",  # unbalanced: latex2mathml would print the brace
        r"\foo{x}",  # an unknown command: latex2mathml would print \foo
        r"\begin{aligned} a &= b \end{aligned}",  # latex2mathml drops the alignment
        r"\begin{foo} x \end{foo}",  # an unknown environment, silently dropped
        r"\unicode{x}",  # ill-formed character reference
        r"\text{<b>x</b>}",  # HTML passed through unescaped
        r"\href{javascript:alert(1)}{x}",
    ],
)
def test_tex_that_does_not_convert_stays_as_source(tex: str) -> None:
    assert tex_to_mathml(tex, display=False) is None
    html = _markdown(f"before ${tex}$ after")
    assert "<math" not in html
    # as nbconvert writes it for MathJax: the TeX between its dollars, HTML-escaped
    escaped = tex.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")
    assert f"${escaped}$" in html


def test_degraded_math_beside_converted_math() -> None:
    maths = _maths(_markdown("$\\foo$ then $y$ then $$\\frac{a}{$$"))
    assert len(maths) == 1 and _leaves(maths[0]) == [("mi", "y")]


def test_page_has_math_and_no_script() -> None:
    """The whole page (notebooks.execute.to_html): MathML in the markdown, no script tag
    (nbconvert's for MathJax, require.js and mermaid), so nothing loaded or run."""
    nb = nbformat.v4.new_notebook()
    nb.cells = [nbformat.v4.new_markdown_cell("$$E = m c^2$$ and `$x$`")]
    html = to_html(nb)
    (math,) = _maths(html)
    assert _leaves(math) == [("mi", "E"), ("mo", "="), ("mi", "m"), ("mi", "c"), ("mn", "2")]
    assert "<code>$x$</code>" in html
    assert re.search(r"<script\b", html) is None
