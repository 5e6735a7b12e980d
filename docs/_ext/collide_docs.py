"""Sphinx glue for collide's documentation (docs/conf.py loads it).

- ``write_api_pages``: one reStructuredText page per public module of collide, found by
  walking the package, so a new module (collide.calibrate, ...) gets its page with no
  edit here. Each name a module defines gets an autosummary page; a package's
  ``__all__`` names that live in a submodule are listed and linked to their home.
- ``derivations`` directive: every :data:`collide.symbolic.DERIVATIONS` entry rendered as
  LaTeX next to the paper's printed form and equation number.
- ``include-read``: links between the READMEs that the site includes are rewritten to the
  pages that include them (the README files stay the single source).
"""

from __future__ import annotations

import importlib
import inspect
import pkgutil
import re
from pathlib import Path

from docutils import nodes
from docutils.statemachine import StringList
from sphinx.util.docutils import SphinxDirective

ROOT = Path(__file__).resolve().parents[2]
DOCS = ROOT / "docs"
# README files included by a page of the site: repository path -> document name
INCLUDED = {
    "README.md": "index",
    "collide/dem/README.md": "guide/dem",
    "paper_figures/README.md": "guide/reproducing",
    "benchmarks/README.md": "guide/benchmarks",
}


# --- API pages ------------------------------------------------------------------------
#: Modules documented by what they do rather than by their functions: the subcommands of
#: the ``collide`` command (see the "Command line" page, generated from the parser).
SKIP_PACKAGES = ("collide.cli.",)


def public_modules(package: str = "collide") -> list[str]:
    """Every importable module of ``package`` whose dotted name has no private part."""
    root = importlib.import_module(package)
    names = [package]
    for info in pkgutil.walk_packages(root.__path__, prefix=package + "."):
        if any(part.startswith("_") for part in info.name.split(".")) \
                or info.name.startswith(SKIP_PACKAGES):
            continue
        names.append(info.name)
    return sorted(names)


def _public(modname: str) -> bool:
    return modname.startswith("collide") and not any(p.startswith("_") for p in modname.split("."))


def home_of(obj) -> str | None:
    """The dotted path an object is documented under: where it is defined."""
    if inspect.ismodule(obj):
        return obj.__name__
    mod = getattr(obj, "__module__", None)
    qual = getattr(obj, "__qualname__", None)
    if isinstance(mod, str) and _public(mod) and qual and (inspect.isclass(obj)
                                                            or inspect.isfunction(obj)):
        return f"{mod}.{qual}"
    return None


def module_members(modname: str) -> tuple[list[str], list[tuple[str, str]]]:
    """(names documented on this module's page, (name, home) listed but documented elsewhere)."""
    mod = importlib.import_module(modname)
    exported = getattr(mod, "__all__", None)
    if exported is None:
        exported = [n for n, o in vars(mod).items() if not n.startswith("_")
                    and (inspect.isfunction(o) or inspect.isclass(o))
                    and getattr(o, "__module__", None) == modname]
    own, elsewhere = [], []
    # names a package re-exports from this module are documented here even if its own
    # __all__ leaves them out
    exported = list(exported) + sorted(n for n in _reexported().get(modname, ())
                                       if n not in exported)
    for name in exported:
        obj = getattr(mod, name)
        home = home_of(obj)
        if inspect.ismodule(obj):
            elsewhere.append((name, obj.__name__))
        elif home is None or home == f"{modname}.{name}":
            own.append(name)
        else:
            elsewhere.append((name, home))
    return own, elsewhere


_REEXPORTED: dict[str, set[str]] | None = None


def _reexported() -> dict[str, set[str]]:
    """{home module: names} of every class and function a package's ``__all__`` names."""
    global _REEXPORTED
    if _REEXPORTED is None:
        _REEXPORTED = {}
        for modname in public_modules():
            mod = importlib.import_module(modname)
            for name in getattr(mod, "__all__", ()):
                obj = getattr(mod, name)
                home = home_of(obj)
                if home and not inspect.ismodule(obj) and home != f"{modname}.{name}":
                    _REEXPORTED.setdefault(home.rsplit(".", 1)[0], set()).add(
                        home.rsplit(".", 1)[1])
    return _REEXPORTED


def _kind(obj) -> str:
    if inspect.isclass(obj):
        return "exception" if issubclass(obj, BaseException) else "class"
    if inspect.isfunction(obj) or inspect.isbuiltin(obj) or hasattr(obj, "py_func"):
        return "function"
    return "data"


def _summary(obj) -> str:
    doc = inspect.getdoc(obj) or ""
    return doc.strip().split("\n\n")[0].replace("\n", " ") if doc else ""


def _data_lines(modname: str, names: list[str]) -> list[str]:
    """``py:data`` entries: the ``#:`` comment, and the LaTeX of a SymPy expression."""
    import sympy as sp
    from sphinx.pycode import ModuleAnalyzer

    mod = importlib.import_module(modname)
    try:
        comments = ModuleAnalyzer.for_module(modname).find_attr_docs()
    except Exception:  # pragma: no cover - a module without source
        comments = {}
    lines = []
    for name in names:
        obj = getattr(mod, name)
        doc = [ln for ln in comments.get(("", name), []) if ln.strip()]
        lines += [f".. py:data:: {name}", ""]
        lines += [f"   {ln}" for ln in doc] + ([""] if doc else [])
        if isinstance(obj, sp.Basic) or (isinstance(obj, (tuple, list)) and obj
                                         and all(isinstance(o, sp.Basic) for o in obj)):
            lines += ["   .. math::", "", f"      {sp.latex(obj)}", ""]
        elif isinstance(obj, dict):
            lines += [f"   A dict of {len(obj)} entries: "
                      + ", ".join(f"``{k}``" for k in list(obj)[:20]) + ".", ""]
        elif isinstance(obj, (int, float, str)):
            lines += [f"   Value: ``{obj!r}``", ""]
        elif not doc:
            lines += [f"   A ``{type(obj).__name__}``.", ""]
    return lines


def write_api_pages(app, config=None) -> None:
    """Write docs/api/<module>.rst for every public module, and docs/api/index.rst."""
    out = DOCS / "api"
    out.mkdir(exist_ok=True)
    modules = public_modules()
    wanted = set()
    titles = {"function": "Functions", "class": "Classes", "exception": "Exceptions",
              "data": "Data and expressions"}
    for modname in modules:
        mod = importlib.import_module(modname)
        own, elsewhere = module_members(modname)
        lines = [f"``{modname}``", "=" * (len(modname) + 4), "", f".. automodule:: {modname}",
                 "   :no-members:", "", f".. currentmodule:: {modname}", ""]
        groups = {}
        for name in own:
            groups.setdefault(_kind(getattr(mod, name)), []).append(name)
        for kind in ("class", "function", "exception"):
            if kind not in groups:
                continue
            lines += [titles[kind], "-" * len(titles[kind]), "",
                      ".. autosummary::", "   :toctree: generated",
                      f"   :template: {'class' if kind == 'exception' else kind}.rst",
                      "   :nosignatures:", ""]
            lines += [f"   {n}" for n in groups[kind]] + [""]
        if elsewhere:
            lines += ["Also exported here", "------------------", "",
                      ".. list-table::", "   :widths: 30 70", ""]
            for name, target in elsewhere:
                obj = getattr(mod, name)
                role = "mod" if inspect.ismodule(obj) else "obj"
                lines += [f"   * - :py:{role}:`{name} <{target}>`", f"     - {_summary(obj)}"]
            lines += [""]
        if "data" in groups:
            lines += [titles["data"], "-" * len(titles["data"]), ""]
            lines += _data_lines(modname, groups["data"])
        sub = [m for m in modules if m.rsplit(".", 1)[0] == modname and m != modname]
        if sub:
            lines += ["Modules", "-------", "", ".. toctree::", "   :maxdepth: 1", ""]
            lines += [f"   {m}" for m in sub] + [""]
        text = "\n".join(lines)
        path = out / f"{modname}.rst"
        wanted.add(path.name)
        if not path.exists() or path.read_text() != text:
            path.write_text(text)
    index = ["API reference", "=============", "",
             "Every public module of collide, generated from its docstrings (numpydoc). "
             "Equation numbers refer to Pöschel, Salueña & Schwager, Phys. Rev. E 64, 011308 "
             "(2001); units are SI at the API. Names re-exported by a package "
             "(``collide.restitution``, ``collide.dem.run``) are documented where they are "
             "defined and linked from the package's page.", "",
             ".. toctree::", "   :hidden:", "", "   collide", "",
             ".. list-table::", "   :widths: 30 70", ""]
    for m in modules:
        index += [f"   * - :mod:`{m}`", f"     - {_summary(importlib.import_module(m))}"]
    index += [""]
    text = "\n".join(index)
    wanted.add("index.rst")
    if not (out / "index.rst").exists() or (out / "index.rst").read_text() != text:
        (out / "index.rst").write_text(text)
    for stale in out.glob("*.rst"):
        if stale.name not in wanted:
            stale.unlink()
    if config is not None:
        # name the pages explicitly: an incremental build's saved document list does not
        # hold a module's page yet when the module is new
        config.autosummary_generate = sorted(f"api/{name}" for name in wanted)


def xref_aliases() -> dict[str, str]:
    """Short type names in numpydoc sections -> their full collide path (unambiguous ones)."""
    seen: dict[str, set[str]] = {}
    for modname in public_modules():
        own, _ = module_members(modname)
        mod = importlib.import_module(modname)
        for name in own:
            if inspect.isclass(getattr(mod, name)):
                seen.setdefault(name, set()).add(f"{modname}.{name}")
    return {k: next(iter(v)) for k, v in seen.items() if len(v) == 1}


def _lookup(path: str):
    """Import ``a.b.c.d`` as far as modules go, then getattr the rest; None if absent."""
    parts = path.split(".")
    for i in range(len(parts), 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:i]))
        except Exception:
            continue
        try:
            for p in parts[i:]:
                obj = getattr(obj, p)
        except AttributeError:
            return None, False
        return obj, True
    return None, False


def resolve_reexport(app, env, node, contnode):
    """Resolve ``collide.dem.run`` to ``collide.dem.runner.run`` (its home), and a reference
    to an existing private name to plain code; a name that does not exist stays dangling
    (and fails the build)."""
    if node.get("refdomain") != "py":
        return None
    target = node["reftarget"].lstrip("~.")
    modname = node.get("py:module")
    candidates = [target]
    if modname:
        candidates.insert(0, f"{modname}.{target}")
        pkg = modname.rsplit(".", 1)[0]
        candidates.insert(1, f"{pkg}.{target}")
    for cand in candidates:
        if not cand.startswith("collide"):
            continue
        obj, found = _lookup(cand)
        if not found:
            continue
        home = home_of(obj)
        if home is None or home == cand:
            if any(p.startswith("_") for p in cand.split(".")):
                return contnode  # exists, private: shown as code, not linked
            continue
        domain = env.get_domain("py")
        ref = node.deepcopy()
        ref["reftarget"] = home
        ref.attributes.pop("py:module", None)
        ref.attributes.pop("py:class", None)
        reftype = "mod" if inspect.ismodule(obj) else "obj"
        found_node = domain.resolve_xref(env, node["refdoc"], app.builder, reftype, home, ref,
                                         contnode)
        if found_node is not None:
            return found_node
    return None


# --- derivations ----------------------------------------------------------------------
class Derivations(SphinxDirective):
    """Render collide.symbolic.DERIVATIONS: derived LaTeX, printed form, equation, source."""

    def run(self):
        from collide import symbolic

        rst = []
        for i, d in enumerate(symbolic.DERIVATIONS, 1):
            eq = f"eq. {d.equation}" if d.equation else "not printed in the paper"
            status = "checked: ``simplify(derived - printed) == 0``" if d.holds() \
                else "**does not hold**"
            title = f"{i}. ``{d.name}`` — {eq}"
            rst += [title, "^" * len(title), "",
                    "Derived by :mod:`collide.symbolic`:", "", ".. math::", "",
                    f"   {d.symbol} = {d.derived_tex()}", "",
                    f"Printed ({d.source}{', ' + eq if d.equation else ''}):", "",
                    ".. math::", "", f"   {d.symbol} = {d.paper_tex()}", "",
                    f"{status} (``tests/test_symbolic.py``).", ""]
            if not d.holds():
                raise self.error(f"derivation {d.name} does not match its printed form")
        node = nodes.section()
        node.document = self.state.document
        self.state.nested_parse(StringList(rst, source="collide.symbolic.DERIVATIONS"),
                                self.content_offset, node, match_titles=True)
        return node.children


# --- docstrings ------------------------------------------------------------------------
_SPANS = re.compile(r"(:math:`[^`]*`|``[^`]*``|`[^`]*`_?)")


def escape_bars(app, what, name, obj, options, lines):
    """Plain-text maths in collide's docstrings writes |x| for an absolute value; reST
    would read it as a substitution reference. Escape ``|`` outside literals, roles and
    math, literal and code blocks (none of collide's docstrings uses substitutions)."""
    block_indent = None
    for i, line in enumerate(lines):
        stripped = line.lstrip()
        indent = len(line) - len(stripped)
        if block_indent is not None:
            if not stripped or indent > block_indent:
                continue
            block_indent = None
        if stripped.startswith((">>>", "...", "|", "+")):
            continue
        if "|" in line:
            parts = _SPANS.split(line)
            lines[i] = "".join(p if k % 2 else re.sub(r"(?<!\\)\|", r"\\|", p)
                               for k, p in enumerate(parts))
        if stripped.startswith(".. ") or stripped.endswith("::"):
            block_indent = indent


# --- the command line ---------------------------------------------------------------------
class CommandLine(SphinxDirective):
    """``collide --help`` and every subcommand's help, from the parser itself."""

    def run(self):
        import argparse
        import os

        from collide import cli
        from collide.errors import EXIT_CODES

        os.environ["COLUMNS"] = "70"
        parser = cli.build_parser()
        rst = ["``collide``", "^^^^^^^^^^^", "", ".. code-block:: text", ""]
        rst += ["   " + ln for ln in parser.format_help().splitlines()] + [""]
        subs = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]

        def walk(prefix, action):
            for name, sub in action.choices.items():
                title = f"``{prefix} {name}``"
                yield title, sub
                for inner in sub._actions:
                    if isinstance(inner, argparse._SubParsersAction):
                        yield from walk(f"{prefix} {name}", inner)

        for action in subs:
            for title, sub in walk("collide", action):
                rst += [title, "^" * len(title), "", ".. code-block:: text", ""]
                rst += ["   " + ln for ln in sub.format_help().splitlines()] + [""]
        rst += ["Exit codes", "^^^^^^^^^^", "", ".. list-table::", "   :header-rows: 1", "",
                "   * - error", "     - exit code"]
        for exc, code in (EXIT_CODES.items() if isinstance(EXIT_CODES, dict) else EXIT_CODES):
            name = getattr(exc, "__name__", str(exc))
            rst += [f"   * - ``{name}``", f"     - {code}"]
        rst += [""]
        node = nodes.section()
        node.document = self.state.document
        self.state.nested_parse(StringList(rst, source="collide.cli.build_parser"),
                                self.content_offset, node, match_titles=True)
        return node.children


def check_parameters_listed(app, what, name, obj, options, lines):
    """numpydoc's PR01 (every parameter listed) for the modules in ``collide_strict_modules``:
    a ratchet, extended module by module as their docstrings are completed."""
    if what not in ("function", "class", "method"):
        return
    modname = getattr(obj, "__module__", "") or ""
    if not any(name.startswith(m + ".") for m in app.config.collide_strict_modules):
        return
    from numpydoc.validate import validate
    from sphinx.util import logging

    try:
        errors = validate(name)["errors"]
    except Exception:  # not importable by name (e.g. a re-export): checked at its home
        return
    for code, message in errors:
        if code == "PR01":
            logging.getLogger(__name__).warning(f"{name}: {code}: {message} ({modname})",
                                                type="collide", subtype="PR01")


# --- README includes -------------------------------------------------------------------
_LINK = re.compile(r"(\]\()([^)#\s]+)(#[^)]*)?\)")


def rewrite_readme_links(app, relative_path, parent_docname, content):
    """Point links between included READMEs at the pages that include them."""
    path = (Path(app.srcdir) / relative_path).resolve() if not Path(relative_path).is_absolute() \
        else Path(relative_path)
    try:
        repo_rel = path.relative_to(ROOT)
    except ValueError:
        return
    if str(repo_rel) not in INCLUDED:
        return
    depth = parent_docname.count("/")

    def fix(m):
        target = m.group(2)
        if "://" in target or target.startswith(("mailto:", "/")):
            return m.group(0)
        resolved = (path.parent / target).resolve()
        try:
            key = str(resolved.relative_to(ROOT))
        except ValueError:
            return m.group(0)
        if key in INCLUDED:
            return f"{m.group(1)}{'../' * depth}{INCLUDED[key]}.md{m.group(3) or ''})"
        return m.group(0)

    content[0] = _LINK.sub(fix, content[0])


def setup(app):
    app.add_config_value("collide_strict_modules", [], "env")
    app.connect("autodoc-process-docstring", check_parameters_listed)
    app.add_directive("derivations", Derivations)
    app.add_directive("collide-command-line", CommandLine)
    app.connect("config-inited", write_api_pages)  # before the sources are collected
    app.connect("missing-reference", resolve_reexport)
    app.connect("autodoc-process-docstring", escape_bars, priority=100)
    app.connect("include-read", rewrite_readme_links)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
