"""``smembed bench <target>``: our figures beside a peer library's or a computed limit, one run.

One module a target (``env``, ``dtw``, ``mds``, ``lspi``, ``suite``, ``cold``, ``scale``), each with
``add_arguments`` and ``run``; results are recorded in ``results/bench/<target>.txt``.
"""
