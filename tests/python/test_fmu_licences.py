"""The packed FMUs carry their licences (FMI 2.0 §2.3) and their documentation links them.

Reads each archive `cargo xtask fmu` wrote (target/fmu/freexo.fmu, override FREEXO_FMU, and
target/fmu/freexo_plant.fmu, FREEXO_PLANT_FMU; they carry the same shared library): the
licence files must be in `documentation/licenses/`, byte-identical to the repository's, the entry
point `license.html` must exist, and every relative link of `documentation/index.html` and
`documentation/licenses/license.html` must resolve to a file in the archive.
"""

import posixpath
import re
import zipfile

import pytest

from conftest import FMU, PLANT_FMU, ROOT

LICENSES = {
    "documentation/licenses/LICENSE-MIT.txt": ROOT / "LICENSE-MIT",
    "documentation/licenses/LICENSE-APACHE.txt": ROOT / "LICENSE-APACHE",
    "documentation/licenses/THIRD-PARTY-fmu.html": ROOT / "licenses" / "THIRD-PARTY-fmu.html",
    "documentation/licenses/FMI-headers-BSD-2-Clause.txt": ROOT / "licenses" / "FMI-headers-BSD-2-Clause.txt",
    "documentation/licenses/mingw-w64-runtime.txt": ROOT / "licenses" / "mingw-w64-runtime.txt",
}


@pytest.fixture(scope="module", params=[FMU, PLANT_FMU], ids=lambda p: p.stem)
def archive(request):
    path = request.param
    assert path.exists(), f"{path} is missing: run `cargo xtask fmu` first (scripts/test.sh does)"
    with zipfile.ZipFile(path) as z:
        yield z


def relative_links(html):
    links = [l.split("#")[0] for l in re.findall(r'href="([^"]*)"', html)]
    return [l for l in links if l and "://" not in l]


def test_licence_files_are_packed_byte_identical(archive):
    names = set(archive.namelist())
    assert "documentation/licenses/license.html" in names
    for entry, source in LICENSES.items():
        assert entry in names, f"{entry} missing from {archive.filename}"
        assert archive.read(entry) == source.read_bytes(), f"{entry} differs from {source}"


def test_third_party_list_names_the_crates_of_the_shared_library(archive):
    html = archive.read("documentation/licenses/THIRD-PARTY-fmu.html").decode()
    for crate in ("nalgebra", "serde_json", "fmi-sys", "freexo-core"):
        assert crate in html, f"THIRD-PARTY-fmu.html does not name {crate}"


@pytest.mark.parametrize("page", ["documentation/index.html", "documentation/licenses/license.html"])
def test_every_relative_link_resolves_inside_the_archive(archive, page):
    names = set(archive.namelist())
    links = relative_links(archive.read(page).decode())
    assert links, f"{page} has no links"
    for link in links:
        target = posixpath.normpath(posixpath.join(posixpath.dirname(page), link))
        assert target in names, f"{page} links {link} -> {target}, not in {archive.filename}"


def test_index_links_the_licence_entry_point(archive):
    links = relative_links(archive.read("documentation/index.html").decode())
    assert "licenses/license.html" in links
