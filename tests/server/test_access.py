"""Access control of the shared world's server, with forged requests: a cross-site form post, a foreign
Host (DNS rebinding), no or a wrong token, a private server, a token file others may read. The forged requests go
to the module's ``pristine`` server: each must be refused, and each test checks that the world is unchanged."""

from __future__ import annotations

import http.client
import json
import shutil
import urllib.parse
from pathlib import Path

import pytest
from server_cases import client

from kb.errors import RemoteError
from kb.remote import SharedWorld, state_quads
from kb import load_kb
from reasoner.cli.serve_process import ServeProcess

UPDATE = "DELETE WHERE { ?s ?p ?o }"


def _raw(url: str, method: str, path: str, body: bytes = b"", **headers: str) -> tuple[int, dict]:
    """One request exactly as given (http.client adds Host only if the headers lack it)."""
    parts = urllib.parse.urlsplit(url)
    conn = http.client.HTTPConnection(parts.hostname, parts.port)
    try:
        conn.putrequest(method, path, skip_host="Host" in headers, skip_accept_encoding=True)
        for k, v in headers.items():
            conn.putheader(k, v)
        conn.putheader("Content-Length", str(len(body)))
        conn.endheaders(body)
        resp = conn.getresponse()
        raw = resp.read()
    finally:
        conn.close()
    try:
        return resp.status, json.loads(raw)
    except ValueError:
        return resp.status, {"body": raw.decode("utf-8", "replace")}


def test_a_cross_site_form_post_is_refused_and_changes_nothing(pristine: ServeProcess) -> None:
    srv = pristine
    before = state_quads(client(srv.url).dataset())
    form = urllib.parse.urlencode({"update": UPDATE}).encode()
    for path in ("/update", "/commit", "/query"):
        code, answer = _raw(srv.url, "POST", path, form, Origin="http://evil.example",
                            **{"Content-Type": "application/x-www-form-urlencoded"})
        assert (code, answer["kind"]) == (403, "origin"), path
    # even with the token (which a web page does not have), a form cannot send a commit
    code, answer = _raw(srv.url, "POST", "/commit", form, Authorization=f"Bearer {srv.token}",
                        **{"Content-Type": "application/x-www-form-urlencoded"})
    assert (code, answer["kind"]) == (415, "rejected")
    assert state_quads(client(srv.url).dataset()) == before


def test_a_foreign_host_header_is_refused_no_dns_rebinding(pristine: ServeProcess) -> None:
    srv = pristine
    port = srv.bind.rsplit(":", 1)[1]
    query = "/query?" + urllib.parse.urlencode({"query": "SELECT * WHERE { ?s ?p ?o }"})
    for host in (f"evil.example:{port}", "evil.example", f"127.0.0.1:{int(port) + 1}"):
        for method, path in (("GET", query), ("GET", "/store")):
            code, answer = _raw(srv.url, method, path, Host=host)
            assert (code, answer["kind"]) == (403, "host"), (host, path)
    code, _ = _raw(srv.url, "GET", query, Host=f"localhost:{port}", Accept="text/tab-separated-values")
    assert code == 200  # the server's own names are fine
    code, _ = _raw(srv.url, "GET", query, Origin=f"http://127.0.0.1:{port}")
    assert code == 200  # and its own origin


def test_a_commit_without_the_token_or_with_a_wrong_one_is_refused(pristine: ServeProcess) -> None:
    srv = pristine
    before = state_quads(client(srv.url).dataset())
    for c in (client(srv.url, token=False), client(srv.url)):
        if c.token is not None:
            c.token = "not-the-token"
        shared = SharedWorld(load_kb(use_env=False), c, name="intruder")
        shared.pull()  # reads are open on a server that is not private
        shared.kb.world.retract_fact("free", "left_arm")
        with pytest.raises(RemoteError, match="needs the server's token") as e:
            shared.push()
        assert e.value.kind == "unauthorized"
    assert state_quads(client(srv.url).dataset()) == before


def test_a_private_server_needs_the_token_for_reads_too(serve) -> None:  # noqa: ANN001
    srv = serve("pick_and_place", "--private")
    with pytest.raises(RemoteError, match="needs the server's token") as e:
        client(srv.url, token=False).query("ASK { ?s ?p ?o }")
    assert e.value.kind == "unauthorized"
    assert client(srv.url).query("ASK { w:small_bottle ?p ?o }").boolean is True


def test_the_token_file_is_the_owners_only_and_one_others_may_read_is_refused(pristine: ServeProcess,
                                                                             tmp_path: Path) -> None:
    assert pristine.token_file is not None and pristine.token_file.stat().st_mode & 0o777 == 0o600
    assert pristine.token_file.read_text().strip() == pristine.token  # the running server's token, owner-only
    readable = tmp_path / "db.token"  # a token file of the same kind that others may read
    shutil.copyfile(pristine.token_file, readable)
    readable.chmod(0o644)
    with pytest.raises(RemoteError, match=r"may be read by others \(mode 644\): chmod 600"):
        ServeProcess(tmp_path / "db", token_file=readable).start()
    assert not (tmp_path / "db").exists()  # refused before any database folder was made
