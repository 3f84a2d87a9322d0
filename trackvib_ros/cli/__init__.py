"""``trackvib <verb>``: argument parsing and exit codes only; the work is in core/io/ros."""
