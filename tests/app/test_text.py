"""User text reaches the page as text: md_text against payloads that are valid CommonMark HTML,
rendered by Panel's own Markdown pane."""

import html
from html.parser import HTMLParser

import panel as pn
import pytest

from app.views.text import md_lines, md_text

PAYLOADS = [
    '<img src=x onerror="alert(1)">.csv',
    "<script>alert(1)</script>",
    '<a href="javascript:alert(1)">click</a>',
    "[click](javascript:alert(1))",
    "![x](x onerror=alert(1))",
    "<svg onload=alert(1)>",
    '<details open ontoggle="alert(1)">x</details>',
    "**bold** _it_ `code` | cell | # head",
    "a &lt;b&gt; entity & ampersand",
    "line\r\nbreak\x00nul",
]


class _Tags(HTMLParser):
    def __init__(self):
        super().__init__()
        self.tags, self.attrs, self.text = [], [], []

    def handle_starttag(self, tag, attrs):
        self.tags.append(tag)
        self.attrs += [a for a, _ in attrs]

    def handle_data(self, data):
        self.text.append(data)


def _render(markdown: str) -> _Tags:
    pane = pn.pane.Markdown(markdown)
    # Panel sends the HTML escaped once; the browser decodes it into the page.
    page = html.unescape(pane._transform_object(pane.object)["object"])
    parser = _Tags()
    parser.feed(page)
    return parser


@pytest.mark.parametrize("payload", PAYLOADS)
def test_user_text_renders_as_literal_text(payload):
    parsed = _render(f"Opened #3 {md_text(payload)}.")
    assert set(parsed.tags) <= {"p", "br"}, parsed.tags
    assert not parsed.attrs
    expected = payload.replace("\r", "").replace("\x00", "")
    assert "".join(parsed.text).replace("\n", "").strip() == \
        f"Opened #3 {expected}.".replace("\n", "")


def test_bullet_list_of_user_text():
    parsed = _render(md_lines(PAYLOADS[:3]))
    assert set(parsed.tags) <= {"ul", "li"}
    assert parsed.tags.count("li") == 3 and not parsed.attrs
