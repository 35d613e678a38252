"""The scenario schema of scenarios/README.md is the pydantic model's: every section and field
of ``PlantScenario`` (which is ``Scenario`` with ``[[units]]`` and ``[waterway]``) is written
there as a TOML key (commented where it has no default worth showing), and no key is written
there that the model does not have."""

from __future__ import annotations

import re
import typing
from pathlib import Path

from pydantic import BaseModel

from hydrocosim.unit.plant_scenario import PlantScenario

README = Path(__file__).resolve().parents[1] / "scenarios" / "README.md"


def model_sections(model: type[BaseModel]) -> dict[str, list[str] | None]:
    """Each top-level field: the fields of its section model, or None for a plain value."""
    out: dict[str, list[str] | None] = {}
    for name, info in model.model_fields.items():
        section = None
        for t in (info.annotation, *typing.get_args(info.annotation)):
            for inner in (t, *typing.get_args(t)):
                if isinstance(inner, type) and issubclass(inner, BaseModel):
                    section = inner
        out[name] = sorted(section.model_fields) if section else None
    return out


def documented_sections(text: str) -> dict[str, set[str]]:
    """The keys of each ``[section]`` of the TOML blocks under "## Schema" (``# key =`` too)."""
    schema = text[text.index("## Schema") :]
    found: dict[str, set[str]] = {}
    current = ""
    for block in re.findall(r"```toml\n(.*?)```", schema, re.S):
        for line in block.splitlines():
            header = re.match(r"^#?\s*\[\[?([\w.]+)\]\]?", line)
            if header:
                current = header.group(1)
                found.setdefault(current, set())
                continue
            key = re.match(r"^#?\s*([A-Za-z_]\w*)\s*=", line)
            if key:
                found.setdefault(current, set()).add(key.group(1))
    return found


def test_the_readme_schema_has_every_section_and_field_of_the_model():
    documented = documented_sections(README.read_text())
    for section, fields in model_sections(PlantScenario).items():
        assert section in documented, f"[{section}] is not in scenarios/README.md"
        missing = sorted(set(fields or ()) - documented[section])
        assert not missing, f"[{section}] fields not in scenarios/README.md: {missing}"


def test_the_readme_schema_names_no_field_the_model_lacks():
    sections = model_sections(PlantScenario)
    for section, keys in documented_sections(README.read_text()).items():
        fields = sections.get(section.split(".")[0])
        if fields is None:  # [parameters] (any catalogue name) and the plain values
            continue
        assert section in sections, f"[{section}] in scenarios/README.md is no section"
        unknown = sorted(keys - set(fields))
        assert not unknown, f"[{section}] keys of scenarios/README.md not in the model: {unknown}"


def test_the_check_sees_a_field_left_out():
    text = README.read_text().replace("scale_to_units", "scale_to_unitz")
    documented = documented_sections(text)
    assert "scale_to_units" not in documented["waterway"]
    assert "scale_to_unitz" in documented["waterway"]
