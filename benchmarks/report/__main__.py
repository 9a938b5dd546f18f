"""``python -m benchmarks.report``: :func:`benchmarks.report.driver.main`."""

from benchmarks.report.driver import main

if __name__ == "__main__":
    main()
