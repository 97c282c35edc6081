"""Issue 10, defects 3 and 18, on a real store: `sql` only queries, reads only the study's files,
and every refusal is one line (the command line in a subprocess, interrupted by a signal too);
paths never reach SQL as text. The statement guard and the folder check are in
tests/test_hostile_sql.py."""

import signal
import subprocess
import sys
import time

import pytest
from hostile import ENV, MISSION, ROOT, cli, config, one_line, snapshot

from pipeline import sqlguard
from pipeline.catalog import literal, reading
from pipeline.runner import run_study
from pipeline.verify import verify
from planner.world import ConfigError


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    out = tmp_path_factory.mktemp("sql") / "tiny"
    run_study(config(), out, executor="serial")
    return out


@pytest.mark.parametrize("query, needle", [
    ("COPY (SELECT 1 AS run) TO '{target}'", "sql: only queries run here (SELECT, WITH ... "
                                             "SELECT, DESCRIBE, SHOW, SUMMARIZE), not COPY"),
    ("SELECT 1; COPY (SELECT 1 AS run) TO '{target}'", "sql: exactly one statement, please "
                                                       "(got 2)"),
    ("ATTACH '{target}.db' AS x", "not ATTACH"),
    ("INSTALL httpfs", "sql: extensions are not allowed here (INSTALL and LOAD)"),
    ("SET enable_external_access = true", "not SET"),
    ("CREATE TABLE t AS SELECT 1", "not CREATE"),
    ("", "sql: the query is empty"),
    ("  ;  -- nothing", "sql: exactly one statement, please (got 0)"),
    ("SELEC 1", "sql: Parser Error: syntax error at or near \"SELEC\""),
])
def test_anything_but_one_query_is_refused_and_the_store_is_untouched(study, query, needle):
    target = study / MISSION.format("missions", 0)
    before = snapshot(study)
    one_line(cli("sql", study, query.format(target=target)), needle)
    assert snapshot(study) == before


@pytest.mark.parametrize("query", [
    "SELECT * FROM read_text('/etc/passwd')",
    "SELECT * FROM read_csv('/etc/passwd')",
    "SELECT * FROM read_text('{root}/manifest.json')",
    "SELECT * FROM read_text('{root}/tables/../manifest.json')",
    "SELECT * FROM glob('/etc/*')",
    "SELECT * FROM read_parquet('http://127.0.0.1:1/x.parquet')",
])
def test_file_functions_reach_only_the_studys_tables(study, query):
    stmt = sqlguard.statement(query.format(root=study.resolve()))
    with pytest.raises(ConfigError, match="file system operations are disabled"):
        with reading(study) as con:
            sqlguard.run(con, stmt, 10)


def test_queries_describe_show_summarize_and_the_studys_own_files(study):
    for query in ("SELECT count(*) FROM missions", "WITH a AS (SELECT 1 AS x) SELECT * FROM a",
                  "DESCRIBE missions", "SHOW TABLES", "SUMMARIZE steps", "FROM fronts LIMIT 1",
                  f"SELECT count(*) FROM read_parquet({literal(study.resolve())}"
                  "|| '/tables/steps/*/*/*.parquet')"):
        with reading(study) as con:
            res = sqlguard.run(con, sqlguard.statement(query), 5)
        assert res.columns and res.rows, query


def test_max_rows_timeout_and_empty_queries_are_one_line(study):
    one_line(cli("sql", study, "SELECT 1", "--max-rows", "-1"),
             "error: --max-rows: must be in [0, 1e+06], got -1")
    one_line(cli("sql", study, "SELECT 1", "--timeout", "nan"), "error: --timeout: nan is not "
                                                                "finite")
    one_line(cli("sql", study, "SELECT count(*) FROM range(100000000000) t(i) WHERE i % 7 = 3",
                 "--timeout", "0.5"), "error: sql: stopped after 0.5 s (--timeout)")
    r = cli("sql", study, "SELECT * FROM range(10)", "--max-rows", "3")
    assert r.returncode == 0 and "(more than 3 rows)" in r.stdout


@pytest.mark.parametrize("signum, code, name", [(signal.SIGINT, 130, "SIGINT (Ctrl-C)"),
                                                (signal.SIGTERM, 143, "SIGTERM")])
def test_ctrl_c_or_sigterm_during_a_query_is_one_line(study, signum, code, name):
    """At any moment: while the modules import, while the views are built, while it runs."""
    for delay in (0.3, 4.0):
        proc = subprocess.Popen([sys.executable, "-m", "pipeline", "sql", str(study),
                                 "SELECT count(*) FROM range(100000000000) t(i) "
                                 "WHERE i % 7 = 3"], cwd=ROOT, env=ENV, stdout=subprocess.PIPE,
                                stderr=subprocess.PIPE, text=True, start_new_session=True)
        time.sleep(delay)
        proc.send_signal(signum)
        _, err = proc.communicate(timeout=60)
        assert (proc.returncode, err.strip()) == (code, f"interrupted by {name}")


def test_a_crafted_out_path_is_never_sql(tmp_path):
    """It was: --out "/tmp/x/a' AS s0; COPY (SELECT 42 AS x) TO '/tmp/x/pwned.csv'; ATTACH
    '/tmp/x/b" ran that COPY when the catalog was built."""
    out = tmp_path / f"a' AS s0; COPY (SELECT 42 AS x) TO '{tmp_path}/pwned.csv'; ATTACH '" \
                     f"{tmp_path}/b"
    summary = run_study(config(runs=1), out, executor="serial")
    assert summary.done == 1 and verify(out) == []
    r = cli("sql", out, "SELECT count(*) AS n FROM missions")
    assert r.returncode == 0 and r.stdout.split("\n")[2].strip() == "1"
    assert not list(tmp_path.rglob("pwned.csv"))
