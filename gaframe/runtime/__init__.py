"""The runtime: what plays a run. It imports the contract and nothing above it.

In the order a run uses them: ``registry`` (entry points, lookup, option checks) and ``builtin``
(the kernel's own evaluators), ``config`` (RunConfig), ``compose`` (a configuration in, every part
built and checked, once), ``loop`` (the generation loop, no files), ``evaluation`` (a
generation's fitness through ``cache``), ``problem`` and ``rollout`` (the game built, one episode
played), ``evaluators`` (serial, processes), ``seeds`` (every random stream), ``directory`` and
``recorder`` (the run directory, no engine), ``elitist`` (the table in words), ``run``, which
puts them together, and ``resume`` (a run continued from its directory).
"""
