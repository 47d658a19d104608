# Tests, then the flagship scenarios; their HTML reports (and the browser tests' screenshots)
# are uploaded as the "reports" artifact. Runs in Debian bookworm so that Debian's chromium
# (/usr/bin/chromium, used by the report's browser tests) is what the tests drive.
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
    env:
      COSIM_SCREENSHOT_DIR: reports/screenshots
    steps:
      - uses: actions/checkout@v4

      - name: System packages (C compiler for the FMUs, Chromium for the report tests)
        run: |
          apt-get update
          apt-get install -y --no-install-recommends build-essential chromium chromium-driver

      - name: Tests
        run: make test PY=python3

      - name: Flagship scenarios
        # both run even if the first fails (a failed run still writes its report); the step
        # fails if either did
        run: |
          status=0
          .venv/bin/cosim run scenarios/paper_numerical.yaml --out reports/paper_numerical || status=1
          .venv/bin/cosim run scenarios/door_opening.yaml --out reports/door_opening || status=1
          exit $status

      - name: Report index
        if: always()
        run: |
          if [ -x .venv/bin/python ]; then
            .venv/bin/python -c "from cosim.report import write_index; print(write_index('reports'))"
          fi

      - name: Upload reports
        if: always()
        uses: actions/upload-artifact@v4
        with:
          name: reports
          path: reports/
          if-no-files-found: warn
