"""The semantic-maps application: command line now, FastAPI server in a later issue."""
