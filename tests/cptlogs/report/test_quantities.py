"""The one cell formatter of the report's and the terminal's tables."""

import math

import numpy as np

from cptlogs.report.quantities import cell_text, quantity_format, text_table


def test_cells_by_quantity():
    assert cell_text(0.874351, quantity_format("mean_error_m")) == "0.87"
    assert cell_text(1.0, quantity_format("success_rate")) == "1.000"
    assert cell_text(np.float64(36.123456789), quantity_format("lat")) == "36.1234568"
    assert cell_text(math.nan, ".2f") == "n/a" and cell_text(None) == ""
    assert cell_text(np.int64(3)) == "3" and cell_text(True) == "yes"
    assert cell_text(np.bool_(False)) == "no" and cell_text("upflow") == "upflow"


def test_text_table_aligns_numbers_right_and_text_left():
    text = text_table(["estimate", "eps_m", "declared"],
                      [("mean", 10.0, np.True_), ("upflow", 2.5, False)])
    assert text.splitlines() == ["estimate  eps_m  declared",
                                 "mean      10.00  yes",
                                 "upflow     2.50  no"]
