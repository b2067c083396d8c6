# Quick start: `make demo` and `make test` (each sets up .venv and builds the C++ core on first use;
# `make demo` installs the base package only, `make test` adds the extras).
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
EXTRAS ?= test,sdpa,baselines,plots,distributed,dev
comma := ,
STAMP := $(VENV)/.installed-$(subst $(comma),-,$(EXTRAS))
MANIFEST := $(VENV)/.python-files
CXX_SOURCES := CMakeLists.txt $(shell find src -name '*.cpp' -o -name '*.hpp')
PY_FILES := $(shell find npoint -name '*.py' | sort)
# the requirements of the documentation site (extra `docs` of pyproject.toml), read from there
DOCS_REQUIRES = $(shell $(BIN)/python -c "import tomllib; print(' '.join(repr(r) for r in tomllib.load(open('pyproject.toml', 'rb'))['project']['optional-dependencies']['docs']))")
# the build requirements of pyproject.toml ([build-system] requires), read from there
BUILD_REQUIRES = $(shell $(BIN)/python -c "import tomllib; print(' '.join(repr(r) for r in tomllib.load(open('pyproject.toml', 'rb'))['build-system']['requires']))")

.PHONY: demo test test-slow lint docs docs-serve bench clean venv compiler FORCE

compiler:
	@command -v $${CXX:-c++} >/dev/null 2>&1 || { \
	  echo "npoint: no C++ compiler ($${CXX:-c++}) found; the compiled core needs a C++17"; \
	  echo "compiler: on Debian/Ubuntu 'apt-get install g++', on macOS 'xcode-select --install'."; \
	  exit 1; }

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip

# The editable install maps module files at install time: re-install when files come or go.
$(MANIFEST): FORCE | $(BIN)/python
	@echo "$(PY_FILES)" | cmp -s - $@ || echo "$(PY_FILES)" > $@

$(STAMP): pyproject.toml $(CXX_SOURCES) $(MANIFEST) | compiler $(BIN)/python
	$(BIN)/python -m pip install --quiet $(BUILD_REQUIRES) "cmake>=3.18" ninja
	$(BIN)/python -m pip install --quiet --no-build-isolation -e ".[$(EXTRAS)]"
	touch $@

# `make demo` needs only the base package: without a full install it installs no extras, and
# with --no-compile (no byte-compilation of every installed module — sympy, scipy, cvxpy: ~8 s
# of a fresh `make demo`; Python compiles what it imports, once).
CORE_STAMP := $(VENV)/.installed-core
$(CORE_STAMP): pyproject.toml $(CXX_SOURCES) $(MANIFEST) | compiler $(BIN)/python
	$(BIN)/python -m pip install --quiet --no-compile $(BUILD_REQUIRES) "cmake>=3.18" ninja
	$(BIN)/python -m pip install --quiet --no-compile --no-build-isolation -e .
	touch $@

venv: $(STAMP)

demo: $(if $(wildcard $(STAMP)),$(STAMP),$(CORE_STAMP))
	$(BIN)/npoint demo

test: $(STAMP)
	$(BIN)/python -m pytest -q

test-slow: $(STAMP)
	$(BIN)/python -m pytest -q -m slow

lint: $(STAMP)
	$(BIN)/ruff check npoint tests benchmarks

# The documentation site (mkdocs-material + mkdocstrings), strict: a broken link, a missing
# reference or a docstring that does not match its signature fails the build. Output: site/.
docs: $(STAMP)
	@$(BIN)/python -c "import mkdocs, mkdocstrings, material" 2>/dev/null || \
	  $(BIN)/python -m pip install --quiet $(DOCS_REQUIRES)
	NO_MKDOCS_2_WARNING=1 $(BIN)/mkdocs build --strict --quiet

docs-serve: docs
	NO_MKDOCS_2_WARNING=1 $(BIN)/mkdocs serve

bench: $(STAMP)
	$(BIN)/python -m pip install --quiet -e ".[peers]" --no-build-isolation
	$(BIN)/python benchmarks/bench_solve.py
	$(BIN)/python benchmarks/bench_fast.py

clean:
	rm -rf $(VENV) build *.egg-info site
