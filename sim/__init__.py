"""The MuJoCo engine driver: push, contact classification, outcomes, batch runs."""
