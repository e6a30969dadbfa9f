"""The issue's accuracy targets, for every category's base instance, through the full path:
spawn, settle, render the default cameras, segment (sim), measure on the contact slice."""

from __future__ import annotations

import pytest

from binomap_core.perception.measure import MeasureReport, measure_instance

CATEGORIES = ["cup", "mug", "bowl", "box", "bottle", "basket", "heavy_basket", "ball"]


@pytest.fixture(scope="session")
def reports() -> dict[tuple[str, bool], MeasureReport]:
    return {
        (c, noise): measure_instance(c, "base", noise=noise, seed=3)
        for c in CATEGORIES
        for noise in (False, True)
    }


@pytest.mark.parametrize("category", CATEGORIES)
def test_noise_free_characteristic_dimension_and_centroid(reports, category):
    r = reports[(category, False)]
    assert abs(r.characteristic_dimension_error_m) <= 0.002
    assert r.centroid_error_m <= 0.003


@pytest.mark.parametrize("category", CATEGORIES)
def test_noisy_characteristic_dimension(reports, category):
    r = reports[(category, True)]
    assert abs(r.characteristic_dimension_error_m) <= 0.005


def test_report_json_has_the_issue_keys(reports):
    data = reports[("bowl", False)].as_dict()
    assert {"category", "size", "true", "measured", "error"} <= set(data)
    for key in ("true", "measured"):
        assert set(data[key]) == {"characteristic_dimension_m", "extents_m", "centroid_m"}
    assert set(data["error"]) == {"characteristic_dimension_m", "centroid_m"}
