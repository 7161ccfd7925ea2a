"""Where campaigns and sweeps run: a Dask cluster (``--local N`` or ``--scheduler ADDRESS``).

dask.distributed is an optional dependency (``pip install 'flexbeam[distributed]'``).

Security: Dask moves pickled Python objects between the client, the scheduler and the workers,
and unpickling runs code.  Whoever can connect to a scheduler can run any code on its workers
and the client, and the other way round.  Run a scheduler only on a trusted network, or with
TLS and certificates (``--scheduler tls://host:8786 --security tls.toml``, :func:`security`),
where the scheduler and the workers accept only peers whose certificate the CA signed.
"""
from __future__ import annotations

import os
from contextlib import contextmanager

from pathlib import Path

from ..errors import ConfigError, FlexbeamError, require

#: keys of a security file's [tls] table (paths relative to the file)
TLS_KEYS = ("ca_file", "cert", "key", "require_encryption")


def _distributed():
    return require("distributed", "running on a Dask cluster", "distributed")


def add_cluster_options(parser, work: str) -> None:
    """The ``--local [N] | --scheduler ADDRESS`` options of the commands that run on Dask.

    Parameters
    ----------
    parser : argparse.ArgumentParser
    work : str
        What runs there, for the help text (e.g. "the cases").
    """
    where = parser.add_mutually_exclusive_group()
    where.add_argument("--local", metavar="N", type=int, nargs="?", const=0,
                       help=f"run {work} on a new Dask LocalCluster of N worker processes (default: the cores)")
    where.add_argument("--scheduler", metavar="ADDRESS", help=f"run {work} on a running Dask scheduler, e.g. "
                                                              "tls://host:8786 (or tcp:// on a trusted network only: "
                                                              "Dask moves pickled Python objects, which run code)")
    parser.add_argument("--security", metavar="FILE", help="TLS settings of the Dask connections: a TOML file with "
                                                           "a [tls] table (ca_file, cert, key, require_encryption); "
                                                           "a tls:// scheduler without it uses Dask's own "
                                                           "distributed.comm.tls configuration")


def is_dask_client(executor) -> bool:
    """True if ``executor`` is a ``distributed.Client``."""
    return type(executor).__module__.startswith("distributed") and hasattr(executor, "gather")


def security(path=None):
    """Dask's TLS settings (``distributed.Security``) from a security file, or from Dask's own
    configuration (``distributed.comm.tls.*``) without one.

    The file is TOML::

        [tls]
        ca_file = "ca.pem"        # the CA that signed every peer's certificate
        cert = "flexbeam.pem"     # this side's certificate (the client's; a LocalCluster's too)
        key = "flexbeam-key.pem"  # its private key (omitted if cert holds it)
        require_encryption = true # refuse tcp:// (the default)

    Parameters
    ----------
    path : str or Path, optional
        The security file (relative paths in it are relative to it).

    Returns
    -------
    distributed.Security

    Raises
    ------
    ConfigError
        An unreadable file, an unknown key, a missing file named in it, or (without a file) a
        Dask configuration with no CA file.
    """
    distributed = _distributed()
    if path is None:
        sec = distributed.Security()
        if not sec.tls_ca_file:
            raise ConfigError("a tls:// scheduler needs certificates: give --security FILE, or set Dask's "
                              "distributed.comm.tls.ca-file (and client cert/key) in its configuration",
                              source="command line", key="--security")
        return sec
    import tomllib

    path = Path(path)
    try:
        table = tomllib.loads(path.read_text(encoding="utf-8")).get("tls")
    except (OSError, tomllib.TOMLDecodeError) as exc:
        raise ConfigError(f"cannot read the security file: {exc}", source=str(path)) from None
    if not isinstance(table, dict) or "ca_file" not in table or "cert" not in table:
        raise ConfigError("the security file needs a [tls] table with ca_file and cert", source=str(path), key="tls")
    unknown = sorted(set(table) - set(TLS_KEYS))
    if unknown:
        raise ConfigError(f"unknown keys {unknown} (allowed: {', '.join(TLS_KEYS)})", source=str(path), key="tls")
    files = {}
    for k in ("ca_file", "cert", "key"):
        if k in table:
            f = (path.parent / str(table[k])).resolve()
            if not f.is_file():
                raise ConfigError(f"{k} = {table[k]!r}: no such file ({f})", source=str(path), key=f"tls.{k}")
            files[k] = str(f)
    require = table.get("require_encryption", True)
    if not isinstance(require, bool):
        raise ConfigError("require_encryption must be true or false", source=str(path), key="tls.require_encryption")
    cert, key = files["cert"], files.get("key")
    return distributed.Security(tls_ca_file=files["ca_file"], tls_client_cert=cert, tls_client_key=key,
                                tls_scheduler_cert=cert, tls_scheduler_key=key, tls_worker_cert=cert,
                                tls_worker_key=key, require_encryption=require)


@contextmanager
def dask_client(local: int | None = None, scheduler: str | None = None, timeout_s: float = 60.0,
                security_file=None):
    """A Dask client of a new LocalCluster or of a running scheduler, closed on exit.

    Parameters
    ----------
    local : int, optional
        Worker processes of a new ``LocalCluster`` (one thread each; 0 or None: the number of
        cores).  Ignored when ``scheduler`` is given.
    scheduler : str, optional
        Address of a running scheduler, e.g. ``tcp://host:8786`` (started with ``dask scheduler``,
        workers with ``dask worker tcp://host:8786 --nthreads 1``).
    timeout_s : float
        For connecting.
    security_file : str or Path, optional
        TLS settings (:func:`security`): with ``scheduler`` it must be a ``tls://`` address (one
        without a file uses Dask's configuration); with ``local`` the cluster talks TLS.

    Yields
    ------
    distributed.Client

    Raises
    ------
    ConfigError
        A bad worker count, TLS settings with a tcp:// address, or unusable TLS settings;
        FlexbeamError if dask.distributed is missing or the scheduler cannot be reached.
    """
    distributed = _distributed()
    cluster = None
    tls = scheduler.startswith("tls://") if scheduler else security_file is not None
    if scheduler and security_file is not None and not tls:
        raise ConfigError(f"--security is for a tls:// scheduler, got {scheduler!r}", source="command line",
                          key="--security")
    sec = security(security_file) if tls else None
    if scheduler:
        try:
            client = distributed.Client(scheduler, timeout=timeout_s, security=sec)
        except (OSError, TimeoutError) as exc:
            raise FlexbeamError(f"cannot reach the Dask scheduler at {scheduler!r}: {exc} (start one with "
                                "`dask scheduler` and workers with `dask worker ADDRESS`; over tls:// the "
                                "certificates must be signed by the same CA)") from None
    else:
        n = local or os.cpu_count() or 1
        if isinstance(n, bool) or not isinstance(n, int) or n < 1:
            raise ConfigError(f"--local must be a positive number of workers, got {local!r}",
                              source="command line", key="--local")
        kw = dict(protocol="tls://", security=sec) if tls else {}
        cluster = distributed.LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                                           dashboard_address=None, **kw)
        client = distributed.Client(cluster, timeout=timeout_s, security=sec)
    try:
        yield client
    finally:
        import logging

        # the nanny warns when it has to kill a worker it is closing; nothing a user can act on
        nanny_log = logging.getLogger("distributed.nanny")
        level = nanny_log.level
        nanny_log.setLevel(logging.ERROR)
        try:
            client.close(timeout=timeout_s)
            if cluster is not None:
                cluster.close(timeout=timeout_s)
        finally:
            nanny_log.setLevel(level)


def n_workers(client) -> int:
    """Number of workers the client's scheduler has now (at least 1)."""
    return max(1, len(client.scheduler_info(n_workers=-1)["workers"]))
