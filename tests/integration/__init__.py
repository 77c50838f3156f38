"""The CLI, the demo, the built-in FE frame, batch runs with services, the browser, end to
end. Every test here is marked ``slow`` (see ``conftest.py``)."""
