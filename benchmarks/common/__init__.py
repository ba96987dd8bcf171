"""The bottom of ``benchmarks/``: what every part shares, importing nothing above it.

``errors`` (:class:`UsageError`), ``io`` (atomic saves and tables, the status record, stopping
on SIGINT/SIGTERM), ``tables`` (markdown tables, CSV, mean ± sd, Spearman), ``machine`` (the
machine and package versions a result ran on), ``timing`` (the benches' median).
"""
