"""The web pages of ``kcf serve`` over HTTP, from a real server on 127.0.0.1 (``tests/knowledge/website.py``):
content negotiation, what each page shows, escaping, the SPARQL sandbox and the runs folder's bounds."""

from __future__ import annotations

import hashlib
import html.parser
import re
import urllib.parse

import pytest

from kcf.knowledge import web
from tests.knowledge.website import HOSTILE, LAST_CURVE

pytestmark = pytest.mark.slow  # the session's site server (it loads the ontologies)
BROWSER = "text/html,application/xhtml+xml,application/xml;q=0.9,*/*;q=0.8"


@pytest.fixture
def served(served_site):
    return served_site  # the session's site (tests/knowledge/conftest.py): these tests only read it


class Page(html.parser.HTMLParser):
    """The tags (name, attributes) and the text of an HTML page."""

    def __init__(self, text: str) -> None:
        super().__init__()
        self.tags: list[tuple[str, dict[str, str | None]]] = []
        self.text_parts: list[str] = []
        self.feed(text)

    def handle_starttag(self, tag, attrs):
        self.tags.append((tag, dict(attrs)))

    def handle_data(self, data):
        self.text_parts.append(data)

    @property
    def text(self) -> str:
        return re.sub(r"\s+", " ", "".join(self.text_parts))

    def all(self, name: str) -> list[dict[str, str | None]]:
        return [attrs for tag, attrs in self.tags if tag == name]


def get(url: str, path: str, accept: str = BROWSER) -> web.Answer:
    return web.request(url + path, headers={"Accept": accept}, limit=10**7)


def page(url: str, path: str, status: int = 200) -> Page:
    answer = get(url, path)
    assert answer.status == status, answer.body[:300]
    assert answer.content_type.startswith("text/html")
    return Page(answer.body.decode())


def rows(parsed: Page) -> int:
    return len(parsed.all("tr")) - 1  # less the header row


def test_programs_keep_the_json_api_and_browsers_get_pages(served):
    for accept in ("*/*", "application/json", "application/json, text/html;q=0.5"):
        answer = get(served.url, f"/items/{served.last}", accept)
        assert answer.content_type.startswith("application/json"), accept
        assert answer.json()["agent"] == "hunter3"
    chosen = get(served.url, "/select?agent=hunter2&task=3v1&grid_size=3", "*/*").json()
    assert chosen and not chosen[0]["known"]
    listing = get(served.url, "/items", "application/json").json()
    assert len(listing) == 4
    query = urllib.parse.urlencode({"query": "ASK { ?s ?p ?o }"})
    assert get(served.url, f"/sparql?{query}", "application/sparql-results+json").json()["boolean"] is True
    assert "hunter3 in 3v1" in page(served.url, f"/items/{served.last}").text


def test_the_items_page_counts_filters_sorts_and_pages(served):
    everything = page(served.url, "/")
    assert "4 items" in everything.text and rows(everything) == 4
    hunter3 = page(served.url, "/?agent=hunter3")
    assert "2 items matching the filter" in hunter3.text and rows(hunter3) == 2
    assert rows(page(served.url, "/?agent=hunter3&task=3v1")) == 1
    worst_first = page(served.url, "/?sort=performance&order=desc").text
    assert worst_first.index("50.0") < worst_first.index("40.0") < worst_first.index("30.0")
    by_episodes = page(served.url, "/?sort=episodes&order=desc").text
    assert by_episodes.index(served.last[:12]) < by_episodes.index(served.hunter1[:12])
    second = page(served.url, "/?per_page=3&page=2")
    assert rows(second) == 1 and "page 2 of 2" in second.text
    assert any(a.get("rel") == "prev" for a in second.all("a"))
    for bad in ("/?per_page=501", "/?page=3&per_page=3", "/?sort=colour", "/?agent=hunter9"):
        assert get(served.url, bad).status in (400, 404), bad


def test_the_item_page_shows_the_description_blob_and_lineage(served):
    middle = page(served.url, f"/items/{served.middle}")
    text = middle.text
    assert "alpha" in text and "0.1" in text and "c0de" in text and "30.00 mean steps" in text
    assert "no recorded learning curve" in text and not middle.all("polyline")  # an older item
    (link,) = [a["href"] for a in middle.all("a") if a.get("href", "").endswith("/blob")]
    blob = web.request(served.url + link, limit=10**7).body
    assert hashlib.sha256(blob).hexdigest() == served.middle and served.middle in text
    edges = {(g["data-source"], g["data-target"]) for g in middle.all("g") if g.get("class") == "edge"}
    assert edges == {(served.hunter1, served.middle), (served.middle, served.last)}
    assert "hunter1 → hunter3, 2v1 → 2v1" in text and "MoveRight" in text
    chain = page(served.url, f"/items/{served.last}")
    drawn = [g for g in chain.all("g") if g.get("class") == "edge"]
    assert len(drawn) == 2 and {a.get("data-item") for a in chain.all("a")} >= {served.hunter1, served.middle}
    (curve,) = [svg for svg in chain.all("svg") if svg.get("id") == "curve"]
    assert curve["role"] == "img" and "episode" in chain.text and "steps to capture" in chain.text
    (line,) = chain.all("polyline")
    assert len((line["points"] or "").split()) == len(LAST_CURVE) == 200  # 200 episodes: kept whole
    assert "over 200 episodes" in chain.text and "from 60.0 steps at first to 21.0" in chain.text
    picture = get(served.url, f"/items/{served.last}/curve.svg", "*/*")  # for every client, not negotiated
    assert picture.status == 200 and picture.content_type.startswith("image/svg+xml")
    assert (line["points"] or "") in picture.body.decode()
    assert get(served.url, f"/items/{served.middle}/curve.svg", "*/*").status == 404  # an older item: none
    assert "learned from scratch" in page(served.url, f"/items/{served.hunter2}").text
    assert "no such item" in page(served.url, "/items/" + "e" * 64, status=404).text


def test_repository_values_are_escaped(served):
    for path in ("/", f"/items/{served.hunter1}"):
        answer = get(served.url, path)
        body = answer.body.decode()
        assert HOSTILE in Page(body).text and "<script" not in body


def test_the_select_page_shows_the_choice_and_its_reason(served):
    unknown = page(served.url, "/select?agent=hunter2&task=3v1&grid_size=3")
    assert "unknown environment" in unknown.text and "through OITM" in unknown.text
    assert rows(unknown) >= 2
    known = page(served.url, "/select?agent=hunter1&task=2v1&grid_size=3")
    assert "own knowledge: hunter1 has learned 2v1" in known.text and served.hunter1[:12] in known.text
    form = page(served.url, "/select")
    assert [f.get("method") for f in form.all("form")] == ["get"]
    assert {o.get("value") for o in form.all("option")} >= {"hunter1", "hunter3", "2v1", "3v1", "3"}


def test_the_sparql_page_runs_the_examples_within_the_sandbox(served):
    form = page(served.url, "/sparql")
    examples = [a["href"] for a in form.all("a") if a.get("href", "").startswith("/sparql?query=")]
    assert len(examples) == 3
    lineage, best, through = (page(served.url, href) for href in examples)
    assert rows(lineage) == 2 and served.hunter1 in lineage.text and served.middle in lineage.text
    assert rows(best) == 3 and served.middle in best.text and served.last not in best.text
    assert rows(through) > 0 and "hunter1_right" in through.text
    for query, message in (
        ("INSERT DATA { <urn:a> <urn:b> <urn:c> }", "HTTP 400"),
        ("SELECT * WHERE { SERVICE <http://127.0.0.1:9/> { ?s ?p ?o } }", "HTTP 400"),
        ("SELECT * FROM <urn:kcf:nothing> WHERE { ?s ?p ?o }", "HTTP 400"),
    ):
        refused = page(served.url, "/sparql?" + urllib.parse.urlencode({"query": query}))
        assert message in refused.text and not refused.all("table"), query


def test_the_runs_pages_serve_reports_from_the_runs_folder_only(served):
    listing = page(served.url, "/runs")
    assert "/runs/demo/" in [a.get("href") for a in listing.all("a")] and "no report yet" in listing.text
    report = get(served.url, "/runs/demo/")
    assert report.status == 200 and b"kcf transfer report" in report.body
    figure = get(served.url, "/runs/demo/figures/overview.png")
    assert figure.status == 200 and figure.body.startswith(b"\x89PNG")
    for path in (
        "/runs/demo/figures/leak.png",
        "/runs/demo/%2E%2E/%2E%2E/secret.html",
        "/runs/..%2Fsecret.html/",
        "/runs/demo/..%2F..%2Fsecret.html",
        "/runs/pending/",
        "/runs/demo/report.py",
    ):
        answer = get(served.url, path)
        assert answer.status == 404 and b"not for the web" not in answer.body, path


def test_every_page_is_readable_without_script_and_writes_nothing(served):
    paths = ["/", f"/items/{served.last}", "/select?agent=hunter2&task=3v1&grid_size=3", "/sparql", "/runs"]
    for path in paths:
        answer = get(served.url, path)
        parsed = Page(answer.body.decode())
        assert not parsed.all("script") and parsed.all("title") and parsed.all("h1"), path
        viewport = [m for m in parsed.all("meta") if m.get("name") == "viewport"]
        assert viewport and "width=device-width" in (viewport[0]["content"] or "")
        assert all((f.get("method") or "get").lower() == "get" for f in parsed.all("form")), path
        assert all(img.get("alt") for img in parsed.all("img")), path


def test_serve_refuses_a_runs_folder_that_is_not_there(tmp_path, capsys):
    from kcf.cli import main

    status = main(["serve", "--repo", str(tmp_path / "repo"), "--runs", str(tmp_path / "nowhere")])
    assert status != 0 and "--runs names no folder" in capsys.readouterr().err
