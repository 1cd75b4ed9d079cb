"""The docs that describe the house match the code: the folders, the modules, the defaults."""

import ast
import re
from pathlib import Path

from lunarnav.io import storage

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "src" / "lunarnav"
LAYERS = ("core", "terrain", "sky", "aiding", "io", "study", "report")


def test_every_layer_folder_has_its_section_in_the_architecture():
    text = (ROOT / "docs" / "architecture.md").read_text()
    folders = sorted(p.name for p in PACKAGE.iterdir() if (p / "__init__.py").is_file())
    assert folders == sorted(LAYERS)
    for layer in LAYERS:
        section = re.search(rf"^## {layer}/ -- .*?(?=^## |\Z)", text, flags=re.MULTILINE | re.DOTALL)
        assert section, layer
        for part in ("**Holds**", "**May import**", "**Entry points**"):
            assert part in section.group(0), (layer, part)


def test_the_readme_names_every_module_of_the_library():
    text = (ROOT / "README.md").read_text()
    start = text.index("The library (`src/lunarnav`) is seven layer folders")
    listing = text[start : text.index("## Reference", start)]
    for layer in LAYERS:
        assert f"`{layer}/`" in listing, layer
        # the aiding layer's modules live in its wings (aiding/models/, filter/, montecarlo/, trades/)
        pattern = "*/*.py" if layer == "aiding" else "*.py"
        for module in sorted((PACKAGE / layer).glob(pattern)):
            if module.name != "__init__.py":
                assert f"`{module.stem}`" in listing, f"{layer}/{module.name} missing from the README list"


def test_the_quantize_mode_default_is_the_codes_everywhere():
    default = storage.ARCHIVE_DEFAULTS["quantize_mode"]
    dataset = (ROOT / "docs" / "dataset.md").read_text()
    assert re.search(rf"^\| `quantize_mode` \| {default} \|", dataset, flags=re.MULTILINE)
    guide = (ROOT / "docs" / "workflow.md").read_text()  # the archive at scale
    assert f"`quantize_mode` ({default}," in guide
    # quantization is off until significant_digits is set
    assert storage.ARCHIVE_DEFAULTS["significant_digits"] is None
    assert "`significant_digits` (none: no\nquantization)" in guide


def test_no_document_points_to_a_module_that_does_not_exist():
    """``lunarnav.x.y`` named in the docs imports (e.g. no lunarnav.datasets)."""
    import importlib

    for doc in [ROOT / "README.md", ROOT / "results" / "README.md", *sorted((ROOT / "docs").glob("*.md"))]:
        for name in sorted(set(re.findall(r"\blunarnav((?:\.[a-z_]+)+)", doc.read_text()))):
            dotted = "lunarnav" + name
            if dotted.rsplit(".", 1)[-1] in {"yaml", "nc", "md", "py", "csv", "tsv", "png", "pdf"}:
                continue  # a file name (workflow/envs/lunarnav.yaml)
            # the longest importable prefix must exist, and the rest must be its attributes
            parts = dotted.split(".")
            for i in range(len(parts), 0, -1):
                try:
                    obj = importlib.import_module(".".join(parts[:i]))
                    break
                except ModuleNotFoundError:
                    continue
            for attr in parts[i:]:
                assert hasattr(obj, attr), f"{doc.name}: {dotted}"
                obj = getattr(obj, attr)


def test_every_library_module_over_800_lines_says_why_it_is_one():
    """issue 26: a module past 800 lines carries a "Why one module" section naming its one concept."""
    long = []
    for path in sorted(PACKAGE.rglob("*.py")):
        text = path.read_text()
        if text.count("\n") > 800:
            doc = ast.get_docstring(ast.parse(text)) or ""
            if "Why one module" not in doc or "one concept" not in doc:
                long.append(str(path.relative_to(PACKAGE)))
    assert not long, long
