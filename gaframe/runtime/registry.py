"""The plugin manager: entry points, load errors, name clashes, lookup.

Each entry point of the ``gaframe`` group is loaded inside its own
try/except; a broken plugin is reported with its distribution's name and the
others keep working. ``GAFRAME_STRICT_PLUGINS=1`` re-raises instead (tests).
Listing plugins imports no game: specs name their factories lazily.
"""

from __future__ import annotations

import difflib
import importlib
import inspect
import math
import os
import re
import warnings
from dataclasses import dataclass
from importlib import metadata
from typing import Any, Iterable, Mapping

import pluggy

from gaframe.contract import hookspecs
from gaframe.contract.checks import raised
from gaframe.contract.errors import GaframeDeprecationWarning, GaframeError, PluginError, deprecated, say_once  # noqa: F401 - say_once: 0.2 callers import it here
from gaframe.contract.specs import KINDS, SPEC_TYPES, ComponentSpec, OperatorSpec

ENTRY_POINT_GROUP = "gaframe"
#: Plugin modules registered by name, without a distribution (comma-separated).
PLUGINS_VARIABLE = "GAFRAME_PLUGINS"
#: Entry-point groups a plugin author may write for ``gaframe`` (as normalize() spells them).
NEAR_GROUPS = ("gaframe", "gaframe-plugins", "gaframe-plugin", "gaframe-hooks")
LOCAL = "local"  # the version a module of GAFRAME_PLUGINS is listed with
STRICT_ENV = "GAFRAME_STRICT_PLUGINS"


@dataclass(frozen=True)
class Provider:
    """Where a spec came from: the distribution and its version."""

    distribution: str
    version: str

    def __str__(self) -> str:
        return f"{self.distribution} {self.version}"


@dataclass(frozen=True)
class Registered:
    spec: ComponentSpec
    provider: Provider
    plugin: str = ""


@dataclass(frozen=True)
class LoadFailure:
    plugin: str
    provider: Provider
    reason: str


def _strict() -> bool:
    return os.environ.get(STRICT_ENV, "").lower() not in ("", "0", "false", "no")


def _kind_of(spec: ComponentSpec) -> str:
    return spec.operator if isinstance(spec, OperatorSpec) else spec.kind




def normalize(distribution: str) -> str:
    """A distribution name as PEP 503 compares them: ``Gaframe_Extras`` -> ``gaframe-extras``."""
    return re.sub(r"[-_.]+", "-", distribution).lower()


class Registry:
    """Every component by kind and name, with its provider.

    A name is looked up bare (``tournament``) or qualified by its distribution
    (``gaframe-selection:tournament``). A bare name that two distributions register
    is ambiguous and asks the user to choose; the qualified name always works.
    """

    def __init__(self) -> None:
        self.manager = pluggy.PluginManager(hookspecs.PROJECT)
        self.manager.add_hookspecs(hookspecs)
        self._providers: dict[str, Provider] = {}
        self.failures: list[LoadFailure] = []
        self.deprecations: dict[str, list[str]] = {}
        self._components: dict[str, dict[str, list[Registered]]] = {kind: {} for kind in KINDS}
        self._collected = False

    # -- building ---------------------------------------------------------------------------
    def register(self, plugin: Any, name: str, provider: Provider) -> None:
        """Register a plugin object (a module) by hand, as the entry points do.

        A function named like a hook that is not one (``gaframe_selection_scheme``), or
        a hook function without ``@gaframe.hookimpl``, is reported here: pluggy would
        silently ignore it.
        """
        self._providers[name] = provider
        self._check_hook_names(plugin, name, provider)
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", GaframeDeprecationWarning)
            self.manager.register(plugin, name=name)
        for warning in caught:
            if issubclass(warning.category, GaframeDeprecationWarning):
                # said when one of its components is used, and by `gaframe plugins`; not on every run
                self.deprecations.setdefault(name, []).append(f"{name} ({provider}): {warning.message}")
            else:  # pragma: no cover - pluggy's own warnings pass through
                warnings.warn_explicit(warning.message, warning.category, warning.filename, warning.lineno)
        self._collected = False

    def _check_hook_names(self, plugin: Any, name: str, provider: Provider) -> None:
        hooks = set(SPEC_TYPES) | {"gaframe_run_started", "gaframe_generation_done", "gaframe_run_finished"}
        functions = [attr for attr in dir(plugin)
                     if attr.startswith(f"{hookspecs.PROJECT}_") and callable(getattr(plugin, attr, None))]
        if not functions:
            where = getattr(plugin, "__name__", type(plugin).__name__)
            self._fail(name, provider, f"{where} defines no gaframe hook (gaframe_environments, "
                                       f"gaframe_perceptions, ...), so it registers nothing: point the entry "
                                       f"point at the module with the @gaframe.hookimpl functions")
        for attr in functions:
            value = getattr(plugin, attr, None)
            marked = hasattr(value, f"{hookspecs.PROJECT}_impl")
            code = getattr(value, "__code__", None)  # the warning points at the function, not at this file
            at = (code.co_filename, code.co_firstlineno) if code is not None else None
            if attr not in hooks:
                close = difflib.get_close_matches(attr, sorted(hooks), n=1)
                hint = f"; did you mean {close[0]}?" if close else "; see docs/hooks.md for the hooks"
                self._fail(name, provider, f"{attr} is not a gaframe hook, so gaframe never calls it{hint}", at)
            elif not marked:
                self._fail(name, provider, f"{attr} lacks the @gaframe.hookimpl decorator, so gaframe never "
                                           f"calls it", at)

    def load_entry_points(self) -> None:
        seen: set[str] = set()
        for ep in metadata.entry_points(group=ENTRY_POINT_GROUP):
            dist = ep.dist
            provider = Provider(dist.name if dist else "?", dist.version if dist else "?")
            key = f"{provider.distribution}:{ep.name}"
            if key in seen or self.manager.has_plugin(key):
                continue  # the same distribution seen twice on sys.path
            seen.add(key)
            try:
                plugin = ep.load()
                self.register(plugin, key, provider)
            except Exception as exc:  # noqa: BLE001 - a broken plugin must not take the others down
                if _strict():
                    raise
                self._fail(key, provider, f"cannot load {ep.value!r}: {type(exc).__name__}: {exc}")
        for dist in metadata.distributions():  # a group that is almost gaframe's: a plugin never loaded
            for ep in dist.entry_points:
                if ep.group != ENTRY_POINT_GROUP and normalize(ep.group) in NEAR_GROUPS:
                    provider = Provider(dist.name, dist.version)
                    key = f"{provider.distribution}:{ep.name}"
                    if key not in seen:
                        seen.add(key)
                        self._fail(key, provider, f"its entry point is in the group {ep.group!r}, which gaframe "
                                                  f"does not read: declare it under "
                                                  f"[project.entry-points.{ENTRY_POINT_GROUP}]")

    def load_local(self, names: str) -> None:
        """Register plugin modules by name, without a distribution: ``GAFRAME_PLUGINS=mygame,mysensors``.

        Each is imported (from ``sys.path``: ``PYTHONPATH=.`` for a module beside you) and
        registered as its own provider, ``mygame local``; a module that cannot be imported is a
        load problem, as a broken entry point is.
        """
        for name in local_names(names):
            if self.manager.has_plugin(f"{name}:local"):
                continue
            provider = Provider(name, LOCAL)
            try:
                module = importlib.import_module(name)
            except Exception as exc:  # noqa: BLE001 - a broken module must not take the others down
                if _strict():
                    raise
                self._fail(f"{name}:local", provider, f"cannot import {name!r} (GAFRAME_PLUGINS): "
                                                      f"{type(exc).__name__}: {exc}")
                continue
            if self.manager.is_registered(module):  # an installed distribution's entry point already has it
                continue
            self.register(module, f"{name}:local", provider)

    def _fail(self, plugin: str, provider: Provider, reason: str, at: tuple[str, int] | None = None) -> None:
        """A load problem: listed by `gaframe plugins`, and warned about (at the plugin's line ``at``, where known)."""
        if _strict():
            raise GaframeError(f"gaframe plugin {plugin} ({provider}): {reason}")
        self.failures.append(LoadFailure(plugin, provider, reason))
        message = f"gaframe plugin {plugin} ({provider}): {reason}"
        if at is None:
            warnings.warn(message, stacklevel=3)
        else:
            warnings.warn_explicit(message, UserWarning, at[0], at[1], module=plugin)

    def _collect(self) -> None:
        if self._collected:
            return
        self._components = {kind: {} for kind in KINDS}
        for hook_name, spec_type in SPEC_TYPES.items():
            hook = getattr(self.manager.hook, hook_name)
            for impl in hook.get_hookimpls():
                provider = self._providers.get(impl.plugin_name, Provider(impl.plugin_name, "?"))
                try:
                    specs = list(_as_iterable(impl.function()))
                    for spec in specs:
                        if not isinstance(spec, spec_type):
                            raise TypeError(
                                f"{hook_name} must yield {spec_type.__name__}, got {type(spec).__name__}"
                            )
                except Exception as exc:  # noqa: BLE001
                    if _strict():
                        raise
                    self._fail(impl.plugin_name, provider, f"{hook_name}: {type(exc).__name__}: {exc}")
                    continue
                for spec in specs:
                    self._add(Registered(spec, provider, impl.plugin_name))
        self._collected = True

    def _add(self, item: Registered) -> None:
        entries = self._components[_kind_of(item.spec)].setdefault(item.spec.name, [])
        if not any(normalize(e.provider.distribution) == normalize(item.provider.distribution) for e in entries):
            entries.append(item)
            entries.sort(key=lambda e: normalize(e.provider.distribution))

    # -- reading ----------------------------------------------------------------------------
    @property
    def clashes(self) -> dict[tuple[str, str], list[Registered]]:
        """Bare names that more than one distribution registers, by (kind, name)."""
        self._collect()
        return {(kind, name): items for kind, table in self._components.items()
                for name, items in sorted(table.items()) if len(items) > 1}

    def names(self, kind: str) -> list[str]:
        self._collect()
        return sorted(self._components[kind])

    def entries(self, kind: str) -> list[Registered]:
        """Every registration of ``kind``, by name (a clashing name once per distribution)."""
        self._collect()
        return [item for name in sorted(self._components[kind]) for item in self._components[kind][name]]

    def get(self, kind: str, name: str) -> Registered:
        """The registered spec of ``kind`` called ``name`` (bare or ``distribution:name``)."""
        self._collect()
        if kind not in self._components:
            raise GaframeError(f"unknown component kind {kind!r}; kinds are {', '.join(KINDS)}")
        table = self._components[kind]
        dist, sep, bare = name.rpartition(":")
        items = table.get(bare, [])
        if sep:
            mine = [i for i in items if normalize(i.provider.distribution) == normalize(dist)]
            if mine:
                return mine[0]
            if items:
                raise GaframeError(f"{kind} {bare!r} is not provided by {dist!r}; it is provided by "
                                   f"{', '.join(str(i.provider) for i in items)}")
        if len(items) > 1:
            choices = " or ".join(self.qualified(i) for i in items)
            raise GaframeError(
                f"{kind} {bare!r} is registered by more than one plugin "
                f"({' and '.join(str(i.provider) for i in items)}); choose one: {choices}"
            )
        if items:
            return items[0]
        available = sorted(table)
        close = difflib.get_close_matches(bare, available, n=1)
        hint = f" Did you mean {close[0]!r}?" if close else ""
        listing = ", ".join(available) if available else "none installed"
        where = f" from {dist!r}" if sep else ""
        failed = ""
        if self.failures:
            first = self.failures[0]
            more = f" and {len(self.failures) - 1} more" if len(self.failures) > 1 else ""
            failed = (f" (plugin problems at load time: {first.plugin} ({first.provider}): {first.reason}{more}; "
                      f"see `gaframe plugins`)")
        raise GaframeError(f"unknown {kind} {bare!r}{where}.{hint} Available: {listing}{failed}")

    @staticmethod
    def qualified(item: Registered) -> str:
        """``distribution:name``: the name that always finds this registration."""
        return f"{item.provider.distribution}:{item.spec.name}"

    def spec(self, kind: str, name: str) -> Any:
        return self.get(kind, name).spec

    def label(self, kind: str, name: str) -> str:
        """How errors name a component: ``selection 'tournament' (gaframe-selection 0.1.0)``."""
        try:
            item = self.get(kind, name)
        except GaframeError:
            return f"{kind} {name!r}"
        return f"{kind} {item.spec.name!r} ({item.provider})"

    def create(self, kind: str, name: str, options: Mapping[str, Any] | None = None, **fixed: Any) -> Any:
        """Build the component ``name`` with user ``options`` and kernel-supplied ``fixed`` args.

        The arguments are checked against the factory's signature first: an option it
        does not take, or one it needs and was not given, is the user's to fix. An
        exception raised inside the factory after that is the plugin's, and is reported
        as the plugin's (a :class:`~gaframe.errors.PluginError`).
        """
        item = self.get(kind, name)
        spec = item.spec
        for message in self.deprecations.get(item.plugin, ()):
            deprecated(message)
        factory = spec.load()
        options = dict(options or {})
        who = self.label(kind, name)
        check_options(factory, options, f"{kind} {spec.name!r}", reserved=set(fixed))
        check_required(factory, {**fixed, **options}, f"{kind} {spec.name!r}", who, set(fixed))
        try:
            return factory(**fixed, **options)
        except GaframeError:
            raise
        except Exception as exc:  # noqa: BLE001 - the plugin's own bug, named as the plugin's
            raise raised(kind, exc, " while being built").named(who) from exc

    def hook(self) -> Any:
        return self.manager.hook

    def provider_of(self, kind: str, name: str) -> Provider:
        return self.get(kind, name).provider


def check_required(factory: Any, given: Mapping[str, Any], what: str, who: str, fixed: set[str]) -> None:
    """Every parameter without a default is given: by the user (an option) or by the kernel."""
    try:
        params = inspect.signature(factory).parameters.values()
    except (TypeError, ValueError):
        return
    for p in params:
        if p.kind in (p.VAR_KEYWORD, p.VAR_POSITIONAL) or p.default is not p.empty or p.name in given:
            continue
        if p.kind is p.POSITIONAL_ONLY:
            raise PluginError(what.split()[0], f"its factory takes {p.name!r} positionally; gaframe passes "
                                               f"every argument by keyword", who)
        raise GaframeError(f"{what} needs option {p.name!r}: --set {_option_prefix(what)}{p.name}=VALUE")


def _option_prefix(what: str) -> str:
    kind = what.split()[0]
    return "" if kind == "environment" else f"{kind}."


def accepted_options(factory: Any) -> tuple[list[str], bool]:
    """Keyword names ``factory`` accepts, and whether it takes ``**kwargs``."""
    try:
        params = inspect.signature(factory).parameters.values()
    except (TypeError, ValueError):
        return [], True
    names = [p.name for p in params if p.kind in (p.KEYWORD_ONLY, p.POSITIONAL_OR_KEYWORD)]
    return names, any(p.kind is p.VAR_KEYWORD for p in params)


def check_options(factory: Any, options: Mapping[str, Any], what: str, reserved: set[str] = frozenset()) -> None:
    """Every option is one the factory takes, of the type of its default value."""
    names, anything = accepted_options(factory)
    if not anything:
        allowed = [n for n in names if n not in reserved and not n.startswith("_")]
        for key in options:
            if key not in allowed:
                close = difflib.get_close_matches(key, allowed, n=1)
                hint = f" Did you mean {close[0]!r}?" if close else ""
                listing = ", ".join(allowed) if allowed else "none"
                raise GaframeError(f"{what} has no option {key!r}.{hint} Its options: {listing}")
    try:
        params = inspect.signature(factory).parameters
    except (TypeError, ValueError):
        return
    for key, value in options.items():
        if key in params:
            check_option_type(what, key, value, params[key].default, params[key].annotation)


#: Annotations that say an option takes one value of that type, not a list of them.
SCALARS = {int: "int", float: "float", str: "str", bool: "bool"}


def check_option_type(what: str, key: str, value: Any, default: Any, annotation: Any = None) -> None:
    """A value of the default's kind: a bool for a bool, an int for an int, a finite number for a
    float, a string for a string. A default of None (or none at all) says nothing, and allows anything.

    A list of such values is allowed (a value per dimension, course, ...), unless the factory's
    annotation is the bare type (``size: int = 5``): then it takes one value, and a list is refused here
    rather than met as a TypeError inside the plugin."""
    if default is inspect.Parameter.empty or default is None:
        return
    scalar = SCALARS.get(annotation, annotation if annotation in SCALARS.values() else None)
    if isinstance(value, (list, tuple)) and scalar is not None and not isinstance(default, (list, tuple)):
        raise GaframeError(f"{what}: option {key!r} takes one value (the factory declares {key}: {scalar}), "
                           f"got {value!r}")
    if isinstance(value, (list, tuple)) and not isinstance(default, (list, tuple)):
        for item in value:  # a value per dimension, course, ...: each of the default's kind
            check_option_type(what, key, item, default)
        return
    number = isinstance(value, (int, float)) and not isinstance(value, bool)
    if isinstance(default, bool):
        ok, want = isinstance(value, bool), "true or false"
    elif isinstance(default, int):
        ok, want = isinstance(value, int) and not isinstance(value, bool), "an integer"
    elif isinstance(default, float):
        ok, want = number and math.isfinite(value), "a finite number"
    elif isinstance(default, str):
        ok, want = isinstance(value, str), "a string (quote it: --set KEY='\"3\"')"
    else:
        return
    if not ok:
        raise GaframeError(f"{what}: option {key!r} must be {want}, got {value!r}")


def _as_iterable(result: Any) -> Iterable[Any]:
    if result is None:
        return ()
    if isinstance(result, ComponentSpec):
        return (result,)
    return result


_default: Registry | None = None


def get_registry(refresh: bool = False) -> Registry:
    """The process-wide registry of installed plugins (the kernel's built-ins included)."""
    global _default
    if _default is None or refresh:
        registry = Registry()
        from gaframe.runtime import builtin

        registry.register(builtin, "gaframe:builtin", Provider("gaframe", _kernel_version()))
        registry.load_entry_points()
        registry.load_local(os.environ.get(PLUGINS_VARIABLE, ""))
        _default = registry
    return _default


def local_names(text: str) -> list[str]:
    """The module names of a ``GAFRAME_PLUGINS`` value: comma-separated, blanks ignored."""
    return [n.strip() for n in text.split(",") if n.strip()]


def use_plugin(module: Any) -> None:
    """Register a plugin module in this process and in every worker it starts: no distribution needed.

    ``module`` is an importable module (or its dotted name) with ``@gaframe.hookimpl`` functions;
    its spec factories name its classes (``"mygame:Corridor"``). Its name joins the environment
    variable ``GAFRAME_PLUGINS``, which worker processes (the ``processes`` evaluator's, a sweep's
    jobs) read when they build their registry.
    """
    name = module if isinstance(module, str) else getattr(module, "__name__", None)
    if not isinstance(name, str) or not name:
        raise GaframeError(f"use_plugin takes a module or its name, got {module!r}")
    if name == "__main__":
        raise GaframeError("use_plugin: a plugin must be a module other processes can import, not __main__; "
                           "put its hooks and classes in a .py file and pass that module")
    try:
        importlib.import_module(name)
    except Exception as exc:  # noqa: BLE001 - the user's module: one line, what it raised
        raise GaframeError(f"use_plugin: cannot import {name!r}: {type(exc).__name__}: {exc}") from exc
    names = local_names(os.environ.get(PLUGINS_VARIABLE, ""))
    if name not in names:
        os.environ[PLUGINS_VARIABLE] = ",".join([*names, name])
    get_registry().load_local(name)


def _kernel_version() -> str:
    try:
        return metadata.version("gaframe")
    except metadata.PackageNotFoundError:  # pragma: no cover - running from a source tree
        return "0+unknown"
