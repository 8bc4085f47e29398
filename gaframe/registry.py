"""The plugin manager: entry points, load errors, name clashes, lookup.

Each entry point of the ``gaframe`` group is loaded inside its own
try/except; a broken plugin is reported with its distribution's name and the
others keep working. ``GAFRAME_STRICT_PLUGINS=1`` re-raises instead (tests).
Listing plugins imports no game: specs name their factories lazily.
"""

from __future__ import annotations

import difflib
import inspect
import os
import warnings
from dataclasses import dataclass
from importlib import metadata
from typing import Any, Iterable, Mapping

import pluggy

from gaframe import hookspecs
from gaframe.errors import GaframeError
from gaframe.specs import KINDS, SPEC_TYPES, ComponentSpec, OperatorSpec

ENTRY_POINT_GROUP = "gaframe"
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


@dataclass(frozen=True)
class LoadFailure:
    plugin: str
    provider: Provider
    reason: str


def _strict() -> bool:
    return os.environ.get(STRICT_ENV, "").lower() not in ("", "0", "false", "no")


def _kind_of(spec: ComponentSpec) -> str:
    return spec.operator if isinstance(spec, OperatorSpec) else spec.kind


class Registry:
    """Every component by kind and name, with its provider."""

    def __init__(self) -> None:
        self.manager = pluggy.PluginManager(hookspecs.PROJECT)
        self.manager.add_hookspecs(hookspecs)
        self._providers: dict[str, Provider] = {}
        self.failures: list[LoadFailure] = []
        self._components: dict[str, dict[str, Registered]] = {kind: {} for kind in KINDS}
        self.clashes: dict[tuple[str, str], list[Registered]] = {}
        self._collected = False

    # -- building ---------------------------------------------------------------------------
    def register(self, plugin: Any, name: str, provider: Provider) -> None:
        """Register a plugin object (a module) by hand, as the entry points do."""
        self.manager.register(plugin, name=name)
        self._providers[name] = provider
        self._collected = False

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

    def _fail(self, plugin: str, provider: Provider, reason: str) -> None:
        self.failures.append(LoadFailure(plugin, provider, reason))
        warnings.warn(f"gaframe plugin {plugin} ({provider}) failed: {reason}", stacklevel=3)

    def _collect(self) -> None:
        if self._collected:
            return
        self._components = {kind: {} for kind in KINDS}
        self.clashes = {}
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
                    self._add(Registered(spec, provider))
        self._collected = True

    def _add(self, item: Registered) -> None:
        kind = _kind_of(item.spec)
        table = self._components[kind]
        name = item.spec.name
        if name in table:
            self.clashes.setdefault((kind, name), [table[name]]).append(item)
        else:
            table[name] = item

    # -- reading ----------------------------------------------------------------------------
    def names(self, kind: str) -> list[str]:
        self._collect()
        return sorted(self._components[kind])

    def entries(self, kind: str) -> list[Registered]:
        self._collect()
        return [self._components[kind][n] for n in sorted(self._components[kind])]

    def get(self, kind: str, name: str) -> Registered:
        """The registered spec of ``kind`` called ``name``, or a GaframeError that helps."""
        self._collect()
        if kind not in self._components:
            raise GaframeError(f"unknown component kind {kind!r}; kinds are {', '.join(KINDS)}")
        if (kind, name) in self.clashes:
            who = " and ".join(str(r.provider) for r in self.clashes[(kind, name)])
            raise GaframeError(
                f"{kind} {name!r} is registered by more than one plugin: {who}; "
                f"uninstall one of them"
            )
        table = self._components[kind]
        if name not in table:
            available = sorted(table)
            close = difflib.get_close_matches(name, available, n=1)
            hint = f" Did you mean {close[0]!r}?" if close else ""
            listing = ", ".join(available) if available else "none installed"
            raise GaframeError(f"unknown {kind} {name!r}.{hint} Available: {listing}")
        return table[name]

    def spec(self, kind: str, name: str) -> Any:
        return self.get(kind, name).spec

    def create(self, kind: str, name: str, options: Mapping[str, Any] | None = None, **fixed: Any) -> Any:
        """Build the component ``name`` with user ``options`` and kernel-supplied ``fixed`` args.

        Unknown option names are refused with the list of those the factory accepts.
        """
        spec = self.spec(kind, name)
        factory = spec.load()
        options = dict(options or {})
        check_options(factory, options, f"{kind} {name!r}", reserved=set(fixed))
        try:
            return factory(**fixed, **options)
        except (TypeError, ValueError) as exc:
            if isinstance(exc, GaframeError):
                raise
            raise GaframeError(f"{kind} {name!r}: {exc}") from exc

    def hook(self) -> Any:
        return self.manager.hook

    def provider_of(self, kind: str, name: str) -> Provider:
        return self.get(kind, name).provider


def accepted_options(factory: Any) -> tuple[list[str], bool]:
    """Keyword names ``factory`` accepts, and whether it takes ``**kwargs``."""
    try:
        params = inspect.signature(factory).parameters.values()
    except (TypeError, ValueError):
        return [], True
    names = [p.name for p in params if p.kind in (p.KEYWORD_ONLY, p.POSITIONAL_OR_KEYWORD)]
    return names, any(p.kind is p.VAR_KEYWORD for p in params)


def check_options(factory: Any, options: Mapping[str, Any], what: str, reserved: set[str] = frozenset()) -> None:
    names, anything = accepted_options(factory)
    if anything:
        return
    allowed = [n for n in names if n not in reserved and not n.startswith("_")]
    for key in options:
        if key not in allowed:
            close = difflib.get_close_matches(key, allowed, n=1)
            hint = f" Did you mean {close[0]!r}?" if close else ""
            listing = ", ".join(allowed) if allowed else "none"
            raise GaframeError(f"{what} has no option {key!r}.{hint} Its options: {listing}")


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
        from gaframe import builtin

        registry.register(builtin, "gaframe:builtin", Provider("gaframe", _kernel_version()))
        registry.load_entry_points()
        _default = registry
    return _default


def _kernel_version() -> str:
    try:
        return metadata.version("gaframe")
    except metadata.PackageNotFoundError:  # pragma: no cover - running from a source tree
        return "0+unknown"
