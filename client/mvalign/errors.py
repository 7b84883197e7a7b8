"""The root of the package's own errors: catch MvalignError for any of them."""


class MvalignError(Exception):
    """Something mvalign says went wrong: a malformed message (DecodeError), a daemon that
    refused or did not answer (DaemonError)."""
