# Build the book from a clean checkout with the README's two commands, and publish it to GitHub Pages on
# pushes to main. Linted by tests/test_workflow.py (actionlint, pinned in environment/requirements.txt).
#
# The job runs in Debian bookworm, the system the project is developed and tested on: its python3 is 3.11, and
# environment/system-deps.sh installs libjs-mathjax, libblas3, liblapack3, chromium and chromium-driver there with apt-get.
# The executed-notebook cache is the builder's artifacts folder (_build/artifacts: the Monte Carlo data and
# the trained surrogate, each stored with the settings it was made with): an exact hit restores the files
# of the same sources; otherwise the newest cache made with the same solver, sampler and pinned environment
# (cranelib/physics, cranelib/inputs, environment/requirements.txt) is restored, and book/build.py reuses a
# file only where its settings match the current ones, rebuilding the rest. A change of the solver or the
# environment starts from an empty cache, so that no number of an older solver reaches the published book.
name: book

on:
  push:
    branches: [main]
  pull_request:
  workflow_dispatch:

permissions:
  contents: read

concurrency:
  group: book-${{ github.ref }}
  cancel-in-progress: ${{ github.event_name == 'pull_request' }}

jobs:
  build:
    runs-on: ubuntu-latest
    container: debian:bookworm
    timeout-minutes: 360
    env:
      DEBIAN_FRONTEND: noninteractive
    steps:
      - name: System tools for the checkout and the caches
        run: |
          apt-get update -qq
          apt-get install -y -qq git ca-certificates make python3 python3-venv zstd

      - uses: actions/checkout@v5

      - name: Package downloads (pip cache)
        uses: actions/cache@v5
        with:
          path: ~/.cache/pip
          key: pip-${{ runner.os }}-bookworm-${{ hashFiles('environment/requirements.txt') }}

      - name: Executed-notebook cache (the book's build artifacts)
        uses: actions/cache@v5
        with:
          path: |
            _build/artifacts
            _build/cache
          key: book-artifacts-${{ runner.os }}-${{ hashFiles('cranelib/physics/**', 'cranelib/inputs/**', 'environment/requirements.txt') }}-${{ hashFiles('cranelib/**', 'book/**', '_config.yml', '_toc.yml') }}
          restore-keys: |
            book-artifacts-${{ runner.os }}-${{ hashFiles('cranelib/physics/**', 'cranelib/inputs/**', 'environment/requirements.txt') }}-

      - name: make book (the paper profile)
        run: make book

      - name: make test
        run: make test

      - name: Upload the site
        if: github.event_name == 'push' && github.ref == 'refs/heads/main'
        uses: actions/upload-pages-artifact@v4
        with:
          path: _build/html

  deploy:
    if: github.event_name == 'push' && github.ref == 'refs/heads/main'
    needs: build
    runs-on: ubuntu-latest
    permissions:
      pages: write
      id-token: write
    environment:
      name: github-pages
      url: ${{ steps.deployment.outputs.page_url }}
    steps:
      - name: Publish to GitHub Pages
        id: deployment
        uses: actions/deploy-pages@v5
