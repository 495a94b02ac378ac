"""The command line ``python3 -m pipeline``: the parser and the dispatch
(``main``), the commands on the runs (``run_commands``: run, status, cancel,
analyse) and on the values (``value_commands``: values, compare), and what
they share (``common``: exit statuses, defaults, the error line)."""
