"""The one page builder every report uses (utils.htmlpage)."""
import math

from drillrig.utils.htmlpage import cell, esc, figure, number, page, table, write_page


def test_text_is_escaped_and_numbers_read_as_the_tables_show_them():
    assert esc("<a & b>") == "&lt;a &amp; b&gt;"
    assert number(None) == "—" and number(math.nan) == "—" and number(1234.5678) == "1235" and number(3) == "3"


def test_a_table_escapes_its_header_and_takes_cells_as_html():
    t = table(["a<b", "c"], [["<b>x</b>", cell("y", "bad")]])
    assert "<th>a&lt;b</th>" in t and "<td><b>x</b></td>" in t and "<td class='bad'>y</td>" in t


def test_the_page_is_written_whole_beside_its_figures(tmp_path):
    path = write_page(tmp_path / "rep", "t & u", ["<h1>h</h1>", figure(tmp_path / "rep" / "f.png")], style="x{}")
    text = path.read_text()
    assert path == tmp_path / "rep" / "index.html" and text == page("t & u", ["<h1>h</h1>", figure("f.png")], "x{}")
    assert "<title>t &amp; u</title>" in text and '<img src="f.png" alt="f">' in text and "x{}</style>" in text
    assert not [p for p in (tmp_path / "rep").iterdir() if p.name != "index.html"]   # no temporary left
