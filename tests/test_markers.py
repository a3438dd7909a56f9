"""Every test module under tests/integration/ starts real processes: each says so with the
`integration` marker (pyproject.toml), so that `-m "not integration"` runs the pure tests alone."""

from __future__ import annotations

from pathlib import Path

INTEGRATION = Path(__file__).parent / "integration"


def test_every_integration_module_carries_the_marker():
    unmarked = [p.name for p in sorted(INTEGRATION.glob("test_*.py"))
                if "\npytestmark = pytest.mark.integration\n" not in p.read_text()]
    assert unmarked == []
