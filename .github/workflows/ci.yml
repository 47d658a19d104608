# Lint, tests, then the flagship scenarios: all in .ci/run, the one CI definition (run it
# locally the same way: bash .ci/run). Their HTML reports (and the browser tests' screenshots)
# are uploaded as the "reports" artifact, also when a step failed. Runs in Debian bookworm so
# that Debian's chromium (/usr/bin/chromium, used by the report's browser tests) is what the
# tests drive.
name: ci

on:
  push:
  pull_request:
  workflow_dispatch:

jobs:
  test:
    runs-on: ubuntu-latest
    container: python:3.11-bookworm
    timeout-minutes: 60
    steps:
      - uses: actions/checkout@v4

      - name: Lint, tests, flagship scenarios
        run: bash .ci/run

      - name: Upload reports
        if: always()
        uses: actions/upload-artifact@v4
        with:
          name: reports
          path: reports/
          if-no-files-found: warn
