"""The tools built on a finished or running run: replay, explain, slim, sweep, the plugin scaffold
and the conformance kit (``kit``, which plugins reach as ``gaframe.testing``). They import the
runtime and the contract, never the front doors (``gaframe.cli``, ``gaframe.api``)."""
