"""The web pages of ``kcf serve`` in a real browser: Debian's headless Chromium through Selenium and
Debian's chromium-driver (``scripts/setup.sh`` installs both; nothing is downloaded at run time).

The server is a real ``kcf serve --runs`` on 127.0.0.1 over the small repository of
``tests/knowledge/website.py`` (made with the repository API). Each test opens pages as a reader would and
asserts what is on the screen; screenshots go to ``$KCF_TEST_ARTIFACTS/browser`` (else the test's tmp_path).
One test runs with JavaScript disabled and gets everywhere by links and GET forms alone. The tests share one
Chromium (and the session's server), each setting up its screen and JavaScript through the DevTools protocol.
"""

from __future__ import annotations

import os
import shutil
from pathlib import Path

import pytest

from tests.knowledge.website import HOSTILE

pytestmark = pytest.mark.slow  # the session's site server, and a browser
CHROMIUM = shutil.which("chromium") or "/usr/bin/chromium"
DRIVER = shutil.which("chromedriver") or "/usr/bin/chromedriver"
PHONE = (390, 844)
PROBE = "data:text/html,<p id=ran>no</p><script>document.getElementById('ran').textContent='yes'</script>"
"""A page whose script, when it runs, says so."""
if not (Path(CHROMIUM).is_file() and Path(DRIVER).is_file()):
    pytestmark = [
        pytestmark,
        pytest.mark.skip(reason="needs Debian's chromium and chromium-driver (scripts/setup.sh)"),
    ]
selenium = pytest.importorskip("selenium", reason="needs the PyPI package selenium (pip install 'kcf[web]')")


@pytest.fixture
def served(served_site):
    return served_site  # the session's site (tests/knowledge/conftest.py): these tests only read it


@pytest.fixture
def artifacts(tmp_path):
    folder = (
        Path(os.environ["KCF_TEST_ARTIFACTS"]) / "browser"
        if os.environ.get("KCF_TEST_ARTIFACTS")
        else tmp_path
    )
    folder.mkdir(parents=True, exist_ok=True)
    return folder


def browser():
    """One headless Chromium for the module (its start costs about a second of CPU): each test sets what it
    needs through the DevTools protocol (no JavaScript, a phone's screen) and puts it back."""
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    options = webdriver.ChromeOptions()
    options.binary_location = CHROMIUM
    for argument in (
        "--headless=new",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-dev-shm-usage",
        "--window-size=1280,900",
        "--no-first-run",
        "--disable-extensions",
    ):
        options.add_argument(argument)
    driver = webdriver.Chrome(service=Service(DRIVER), options=options)
    driver.set_page_load_timeout(60)
    return driver


@pytest.fixture(scope="module")
def chromium():
    driver = browser()
    yield driver
    driver.quit()


@pytest.fixture
def chrome(chromium):
    """The module's Chromium with JavaScript (checked: a page's script runs), in a desktop window."""
    chromium.set_window_size(1280, 900)
    chromium.get(PROBE)
    assert css(chromium, "#ran")[0].text == "yes"
    return chromium


@pytest.fixture
def chrome_without_script(chrome):
    """The same with JavaScript disabled for the pages (checked: a page's script does not run)."""
    chrome.execute_cdp_cmd("Emulation.setScriptExecutionDisabled", {"value": True})
    chrome.get(PROBE)
    assert css(chrome, "#ran")[0].text == "no"
    yield chrome
    chrome.execute_cdp_cmd("Emulation.setScriptExecutionDisabled", {"value": False})


@pytest.fixture
def phone(chrome):
    """The same on a phone's screen: a window is at least 500 pixels wide, so the screen is emulated."""
    metrics = {"width": PHONE[0], "height": PHONE[1], "deviceScaleFactor": 1, "mobile": True}
    chrome.execute_cdp_cmd("Emulation.setDeviceMetricsOverride", metrics)
    chrome.execute_cdp_cmd("Emulation.setTouchEmulationEnabled", {"enabled": True})
    yield chrome
    chrome.execute_cdp_cmd("Emulation.setTouchEmulationEnabled", {"enabled": False})
    chrome.execute_cdp_cmd("Emulation.clearDeviceMetricsOverride", {})


def shot(driver, folder: Path, name: str) -> None:
    height = driver.execute_script("return document.documentElement.scrollHeight")
    width = driver.get_window_size()["width"]
    driver.set_window_size(width, min(max(height + 150, 600), 4000))
    assert driver.save_screenshot(str(folder / f"{name}.png"))


def no_alert(driver) -> bool:
    from selenium.common.exceptions import NoAlertPresentException

    try:
        _ = driver.switch_to.alert
    except NoAlertPresentException:
        return True
    return False


def follow(driver, element) -> None:
    """Click a link or a submit button and wait until the next page has replaced this one."""
    from selenium.webdriver.support.ui import WebDriverWait

    page = css(driver, "html")[0]
    element.click()
    WebDriverWait(driver, 60).until(lambda _: replaced(page))
    WebDriverWait(driver, 60).until(lambda d: d.execute_script("return document.readyState") == "complete")


def replaced(page) -> bool:
    """Whether the element ``page`` has left the document (selenium's ``staleness_of``, also when Chromium,
    in the middle of the navigation, says so in other words: "Node with given id does not belong to the
    document")."""
    from selenium.common.exceptions import StaleElementReferenceException, WebDriverException

    try:
        page.is_enabled()
    except StaleElementReferenceException:
        return True
    except WebDriverException as error:
        if "does not belong to the document" in str(error):
            return True
        raise
    return False


def css(driver, selector):
    from selenium.webdriver.common.by import By

    return driver.find_elements(By.CSS_SELECTOR, selector)


def test_every_page_in_chromium(served, chrome, artifacts):
    chrome.get(served.url + "/")
    assert chrome.title.startswith("Knowledge repository")
    assert "4 items" in css(chrome, "#count")[0].text and len(css(chrome, "#items tbody tr")) == 4
    cells = [row.text for row in css(chrome, "#items tbody tr")]
    assert any(HOSTILE in row for row in cells), cells  # shown as text, not run
    assert not css(chrome, "script") and no_alert(chrome)
    shot(chrome, artifacts, "items")

    chrome.get(f"{served.url}/items/{served.middle}")
    edges = {
        (g.get_attribute("data-source"), g.get_attribute("data-target"))
        for g in css(chrome, "#lineage g.edge")
    }
    assert edges == {(served.hunter1, served.middle), (served.middle, served.last)}
    labels = " ".join(t.text for t in css(chrome, "#lineage g.edge text"))
    assert "hunter1 → hunter3, 2v1 → 2v1" in labels and "meets:" in labels
    assert css(chrome, "#lineage")[0].size["width"] > 300  # drawn, not an empty box
    assert served.middle == css(chrome, "#checksum")[0].text
    assert "MoveRight" in css(chrome, "#derivations")[0].text
    assert "no recorded learning curve" in css(chrome, "#no-curve")[0].text  # an older item
    shot(chrome, artifacts, "item")

    chrome.get(f"{served.url}/items/{served.last}")
    (curve,) = css(chrome, "#curve")
    assert curve.is_displayed() and curve.size["width"] == 520 and curve.size["height"] == 280  # full size
    assert curve.get_attribute("role") == "img"
    assert "Learning curve of item" in css(chrome, "#curve-title")[0].get_attribute("textContent")
    assert len(css(chrome, "#curve polyline")[0].get_attribute("points").split()) == 200
    axis = {t.text for t in css(chrome, "#curve text.axis-label")}
    assert axis == {"episode", "steps to capture"}
    assert chrome.execute_script(  # the line is drawn across the plot, not collapsed to a point
        "return document.querySelector('#curve polyline').getBBox().width"
    ) > 300
    shot(chrome, artifacts, "item-curve")

    chrome.get(f"{served.url}/select?agent=hunter2&task=3v1&grid_size=3")
    chosen = css(chrome, "#chosen")[0].text
    assert "unknown environment" in chosen and "through OITM" in chosen
    shot(chrome, artifacts, "select")

    chrome.get(f"{served.url}/sparql")
    follow(chrome, css(chrome, "#examples a")[1])  # the best item per agent type
    header = [th.text for th in css(chrome, "#results thead th")]
    assert header == ["agentName", "item", "meanSteps"] and len(css(chrome, "#results tbody tr")) == 3
    shot(chrome, artifacts, "sparql")

    chrome.get(f"{served.url}/runs")
    follow(chrome, css(chrome, "#runs a")[0])
    assert "kcf transfer report" in chrome.page_source
    assert (
        chrome.execute_script("return document.querySelector('img').naturalWidth") == 2
    )  # the figure loaded
    shot(chrome, artifacts, "report")


def test_the_pages_fit_a_phone(served, phone, artifacts):
    driver = phone
    pages = (
        ("phone-items", "/"),
        ("phone-item", f"/items/{served.last}"),
        ("phone-select", "/select?agent=hunter2&task=3v1&grid_size=3"),
    )
    for name, path in pages:
        driver.get(served.url + path)
        assert driver.execute_script("return window.innerWidth") == PHONE[0]
        overflow = driver.execute_script(
            "return document.documentElement.scrollWidth - document.documentElement.clientWidth"
        )
        assert overflow <= 1, (path, overflow)  # wide tables and the graph scroll inside their box
        if name == "phone-item":  # the learning curve scales down to the screen
            (curve,) = css(driver, "#curve")
            assert curve.is_displayed() and 300 <= curve.size["width"] <= PHONE[0]
            driver.execute_script("arguments[0].scrollIntoView()", curve)
            assert curve.screenshot(str(artifacts / "phone-curve.png"))
        shot(driver, artifacts, name)


def test_the_pages_work_without_javascript(served, chrome_without_script, artifacts):
    from selenium.webdriver.support.ui import Select

    driver = chrome_without_script
    driver.get(served.url + "/")
    Select(css(driver, "select[name=agent]")[0]).select_by_value("hunter3")
    follow(driver, css(driver, "form button")[0])
    assert "2 items matching the filter" in css(driver, "#count")[0].text
    follow(driver, css(driver, "#items thead a")[3])  # sort by performance
    first = css(driver, "#items tbody tr")[0].text
    assert served.middle[:12] in first or served.last[:12] in first
    follow(driver, css(driver, f"a[href='/items/{served.last}']")[0])
    assert len(css(driver, "#lineage g.edge")) == 2
    follow(driver, css(driver, "header nav a")[1])  # Select
    Select(css(driver, "select[name=agent]")[0]).select_by_value("hunter1")
    Select(css(driver, "select[name=task]")[0]).select_by_value("2v1")
    Select(css(driver, "select[name=grid_size]")[0]).select_by_value("3")
    follow(driver, css(driver, "form button")[0])
    assert "own knowledge" in css(driver, "#chosen")[0].text
    shot(driver, artifacts, "no-javascript-select")
    driver.get(served.url + "/sparql")
    follow(driver, css(driver, "#examples a")[0])
    follow(driver, css(driver, "form button")[0])  # the query is in the form: run it again from there
    assert len(css(driver, "#results tbody tr")) == 2
    shot(driver, artifacts, "no-javascript-sparql")
