"""The small markdown renderer of the method documents, on the constructs they use."""

from __future__ import annotations

from app.methods.markdown import inline, render, slug


def test_headings_get_anchors_without_their_section_numbers_and_unique() -> None:
    doc = render(
        "# Method: x\n\n## 2. The quantity and its sign\n\n## 10. Warnings\n\n### Warnings\n"
    )
    assert [h.anchor for h in doc.headings] == [
        "method-x",
        "the-quantity-and-its-sign",
        "warnings",
        "warnings-2",
    ]
    assert doc.title == "Method: x"
    assert '<h2 id="the-quantity-and-its-sign">The quantity and its sign' not in doc.html
    assert '<h2 id="the-quantity-and-its-sign">2. The quantity and its sign' in doc.html
    assert slug("Exact solution from two points (`up_vector_two_point`)") == (
        "exact-solution-from-two-points-up-vector-two-point"
    )
    assert slug("7. Conformity (ISO/IEC 17025:2017 §7.8.6; ILAC-G8:2019)") == (
        "conformity-iso-iec-17025-2017-7-8-6-ilac-g8-2019"
    )


def test_text_is_escaped_and_code_keeps_its_stars() -> None:
    assert inline("pass < conditional_pass & <b>") == "pass &lt; conditional_pass &amp; &lt;b&gt;"
    assert inline("`a*b*c` and *this*") == "<code>a*b*c</code> and <em>this</em>"
    assert inline("**ϑ > 0**: the *first* quadrant") == (
        "<strong>ϑ &gt; 0</strong>: the <em>first</em> quadrant"
    )
    assert inline("`<script>`") == "<code>&lt;script&gt;</code>"


def test_links_go_through_the_link_target() -> None:
    html = inline(
        "see [fiducial.md](fiducial.md) and [x](fiducial.md#warnings)", lambda t: "/m/" + t
    )
    assert '<a href="/m/fiducial.md">fiducial.md</a>' in html
    assert '<a href="/m/fiducial.md#warnings">x</a>' in html
    assert inline('[a](x"onclick=y)') == '<a href="x&quot;onclick=y">a</a>'


def test_lists_with_continuation_lines_tables_and_code_blocks() -> None:
    source = "\n".join(
        [
            "Intro line one",
            "line two.",
            "",
            "- first item",
            "  continued",
            "- second",
            "",
            "3. third, starting at 3",
            "   continued",
            "4. fourth",
            "",
            "| a | b |",
            "|---|---|",
            "| `x | y` | **z** |",
            "",
            "    ϑ = (−q1 + q2) / (2 s)        [rad]",
            "",
            "    second <line>",
            "",
            "```python",
            "x = 1 < 2",
            "```",
        ]
    )
    html = render(source).html
    assert "<p>Intro line one line two.</p>" in html
    assert "<ul><li>first item continued</li><li>second</li></ul>" in html
    assert '<ol start="3"><li>third, starting at 3 continued</li><li>fourth</li></ol>' in html
    assert '<th scope="col">a</th>' in html and "<td><code>x | y</code></td>" in html
    assert "<td><strong>z</strong></td>" in html
    assert (
        "<pre><code>ϑ = (−q1 + q2) / (2 s)        [rad]\n\nsecond &lt;line&gt;</code></pre>" in html
    )
    assert '<pre><code class="language-python">x = 1 &lt; 2</code></pre>' in html
