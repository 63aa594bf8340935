"""HTTPS for the venue LAN: a self-signed certificate made once, kept and reused, and the SSL context.

Phone browsers give the camera and the motion sensors only to secure pages, so the server speaks
HTTPS. ``--self-signed`` makes an EC P-256 certificate whose SubjectAltName lists this machine's
host name, ``localhost``, its LAN addresses and loopback, valid for 397 days (the longest phone
browsers accept), and keeps it in ``$XDG_CONFIG_HOME/arianna/tls/`` (``~/.config/arianna/tls/``):
the next start reuses it, so a phone that accepted it once is not asked again. A new one is made
only when it expires within 30 days or the machine has an address it does not name. The LAN
addresses are found without sending anything: the host name's addresses, and the source address
the kernel would pick for a route out (a UDP ``connect`` sends no packet).
"""

from __future__ import annotations

import datetime as dt
import ipaddress
import os
import socket
import ssl
from pathlib import Path

from runtime.errors import UsageError
from runtime.fsio import atomic_write_bytes

__all__ = ["lan_addresses", "self_signed", "ssl_context", "tls_dir", "VALID_DAYS"]

VALID_DAYS = 397  # [days] phone browsers refuse server certificates valid for longer
RENEW_DAYS = 30  # [days] a certificate expiring this soon is renewed


def tls_dir() -> Path:
    """Where the self-signed certificate is kept."""
    base = os.environ.get("XDG_CONFIG_HOME") or str(Path.home() / ".config")
    return Path(base) / "arianna" / "tls"


def lan_addresses() -> list[str]:
    """This machine's IPv4/IPv6 addresses that a phone on the LAN can reach (no loopback)."""
    found: list[str] = []
    try:
        for info in socket.getaddrinfo(socket.gethostname(), None):
            found.append(info[4][0])
    except OSError:
        pass
    for family, probe in ((socket.AF_INET, ("10.255.255.255", 1)), (socket.AF_INET6, ("fd00::1", 1))):
        try:
            with socket.socket(family, socket.SOCK_DGRAM) as s:
                s.connect(probe)  # UDP: no packet is sent, the kernel only picks the source address
                found.append(s.getsockname()[0])
        except OSError:
            pass
    out = []
    for a in found:
        ip = ipaddress.ip_address(a.split("%")[0])
        if not (ip.is_loopback or ip.is_link_local or ip.is_unspecified) and str(ip) not in out:
            out.append(str(ip))
    return out


def _names() -> tuple[list[str], list[str]]:
    host = socket.gethostname()
    dns = sorted({host, "localhost"} | ({host + ".local"} if "." not in host else set()))
    return dns, ["127.0.0.1", "::1", *lan_addresses()]


def _covers(cert_path: Path, dns: list[str], ips: list[str]) -> bool:
    from cryptography import x509

    try:
        cert = x509.load_pem_x509_certificate(cert_path.read_bytes())
        san = cert.extensions.get_extension_for_class(x509.SubjectAlternativeName).value
    except (OSError, ValueError, x509.ExtensionNotFound):
        return False
    have_ip = {str(a) for a in san.get_values_for_type(x509.IPAddress)}
    have_dns = set(san.get_values_for_type(x509.DNSName))
    left = cert.not_valid_after_utc - dt.datetime.now(dt.timezone.utc)
    return set(ips) <= have_ip and set(dns) <= have_dns and left > dt.timedelta(days=RENEW_DAYS)


def self_signed(folder: Path | None = None) -> tuple[Path, Path, bool]:
    """(cert, key, made_now): the kept certificate, made first when missing, expiring or incomplete."""
    folder = folder or tls_dir()
    cert_path, key_path = folder / "cert.pem", folder / "key.pem"
    dns, ips = _names()
    if cert_path.is_file() and key_path.is_file() and _covers(cert_path, dns, ips):
        return cert_path, key_path, False
    cert_pem, key_pem = _make(dns, ips)
    old = os.umask(0o077)  # the key is readable by its owner only, from its first byte
    try:
        folder.mkdir(parents=True, exist_ok=True)
        atomic_write_bytes(key_path, key_pem)
        os.chmod(key_path, 0o600)
        atomic_write_bytes(cert_path, cert_pem)
    except OSError as exc:
        raise UsageError(f"cannot keep the certificate: {exc.strerror or exc}", where=str(folder),
                         hint="set XDG_CONFIG_HOME to a writable folder, or give --cert and --key") from exc
    finally:
        os.umask(old)
    os.chmod(cert_path, 0o644)
    return cert_path, key_path, True


def _make(dns: list[str], ips: list[str]) -> tuple[bytes, bytes]:
    from cryptography import x509
    from cryptography.hazmat.primitives import hashes, serialization
    from cryptography.hazmat.primitives.asymmetric import ec
    from cryptography.x509.oid import ExtendedKeyUsageOID, NameOID

    key = ec.generate_private_key(ec.SECP256R1())
    name = x509.Name([x509.NameAttribute(NameOID.COMMON_NAME, f"ARIANNA venue server {socket.gethostname()}"[:64])])
    now = dt.datetime.now(dt.timezone.utc)
    san = [x509.DNSName(d) for d in dns] + [x509.IPAddress(ipaddress.ip_address(i)) for i in ips]
    cert = (x509.CertificateBuilder().subject_name(name).issuer_name(name).public_key(key.public_key())
            .serial_number(x509.random_serial_number()).not_valid_before(now - dt.timedelta(minutes=5))
            .not_valid_after(now + dt.timedelta(days=VALID_DAYS))
            .add_extension(x509.SubjectAlternativeName(san), critical=False)
            .add_extension(x509.BasicConstraints(ca=False, path_length=None), critical=True)
            .add_extension(x509.ExtendedKeyUsage([ExtendedKeyUsageOID.SERVER_AUTH]), critical=False)
            .sign(key, hashes.SHA256()))
    key_pem = key.private_bytes(serialization.Encoding.PEM, serialization.PrivateFormat.PKCS8,
                                serialization.NoEncryption())
    return cert.public_bytes(serialization.Encoding.PEM), key_pem


def ssl_context(cert: Path, key: Path) -> ssl.SSLContext:
    """A server TLS context (TLS 1.2+) from PEM files.

    Raises:
        UsageError: the files are missing or are not a matching certificate and key.
    """
    ctx = ssl.create_default_context(ssl.Purpose.CLIENT_AUTH)
    ctx.minimum_version = ssl.TLSVersion.TLSv1_2
    try:
        ctx.load_cert_chain(str(cert), str(key))
    except (OSError, ssl.SSLError) as exc:
        raise UsageError(f"cannot use this certificate and key: {exc}", where=f"{cert}, {key}",
                         hint="give a PEM certificate (--cert) and its private key (--key), or use --self-signed")
    return ctx
