"""The experiments' shared helpers: the table writer and the rank correlation."""

from smembed.benchmarks.common.tables import markdown_table


def test_markdown_table_formats_cells():
    assert markdown_table(["x", "y", "z"], [[0.12345, None, 7]], digits=2).splitlines() == [
        "| x | y | z |",
        "|---|---|---|",
        "| 0.12 | - | 7 |",
    ]


def test_aligned_markdown_table_pads_every_column_to_its_widest_cell():
    lines = markdown_table(["n", "seconds"], [["2,000", 0.5]], align=True).splitlines()
    assert lines == ["| n     | seconds |", "|-------|---------|", "| 2,000 | 0.500   |"]
    assert len({len(line) for line in lines}) == 1


def test_spearman_skips_unknown_pairs_and_is_none_when_undefined():
    from smembed.benchmarks.common.tables import spearman

    assert spearman([1, 2, None, 3, 4], [9, 7, 1, 5, 1]) == (-1.0, 4)
    assert spearman([1, 2, 3], [5, 5, 5]) == (None, 3)  # a constant side has no ranks
    assert spearman([1, None, 2], [1, 2, 3]) == (None, 2)
