-- heredity run database, schema 1.
-- One row per experiment run; one row per individual, written before it is evaluated.

CREATE TABLE meta (
    key   TEXT PRIMARY KEY,
    value TEXT NOT NULL
);
INSERT INTO meta (key, value) VALUES ('application', 'heredity'), ('schema', '1');

CREATE TABLE experiments (
    id              INTEGER PRIMARY KEY,
    name            TEXT    NOT NULL,
    encoding        TEXT    NOT NULL,
    run             INTEGER NOT NULL,             -- index of this run among the config's runs
    runs            INTEGER NOT NULL,             -- runs planned when this one was created
    seed            INTEGER NOT NULL,             -- u64 stored as its i64 bit pattern
    population_size INTEGER NOT NULL,
    generations     INTEGER NOT NULL,
    config          TEXT    NOT NULL,             -- the full TOML text
    config_json     TEXT    NOT NULL,             -- the parsed config with every default filled in
    code_version    TEXT    NOT NULL,
    created_at      TEXT    NOT NULL,
    finished_at     TEXT,
    UNIQUE (name, run)
);

CREATE TABLE generations (
    experiment_id  INTEGER NOT NULL REFERENCES experiments (id),
    generation     INTEGER NOT NULL,
    encoding_state TEXT,                          -- what the encoding needs to continue exactly (JSON)
    created_at     TEXT    NOT NULL,
    completed_at   TEXT,
    wall_seconds   REAL,                          -- dispatch to last result
    master_seconds REAL,                          -- variation + database writes
    PRIMARY KEY (experiment_id, generation)
);

CREATE TABLE individuals (
    id             INTEGER PRIMARY KEY,
    experiment_id  INTEGER NOT NULL REFERENCES experiments (id),
    generation     INTEGER NOT NULL,
    position       INTEGER NOT NULL,              -- index within its generation
    parent1_id     INTEGER REFERENCES individuals (id),
    parent2_id     INTEGER REFERENCES individuals (id),
    genotype       BLOB    NOT NULL,              -- heredity.v1.Genotype, protobuf
    genotype_json  TEXT    NOT NULL,
    eval_seed      INTEGER NOT NULL,
    status         TEXT    NOT NULL DEFAULT 'pending' CHECK (status IN ('pending', 'ok', 'failed')),
    failure        TEXT,
    fitness        REAL,
    speed          REAL,
    balance        REAL,
    size           INTEGER,
    joints         INTEGER,
    bricks         INTEGER,
    extent_x       INTEGER,
    extent_y       INTEGER,
    extent_z       INTEGER,
    proportion     REAL,
    coverage       REAL,
    limbs          REAL,
    symmetry       REAL,
    branching      REAL,
    attempts       INTEGER NOT NULL DEFAULT 0,
    worker         TEXT,
    wall_seconds   REAL,
    evaluated_at   TEXT,
    UNIQUE (experiment_id, generation, position)
);

CREATE INDEX individuals_by_parent1 ON individuals (parent1_id);
CREATE INDEX individuals_by_parent2 ON individuals (parent2_id);
CREATE INDEX individuals_by_status ON individuals (experiment_id, status);

-- Every (child, parent) edge of the lineage graph; walk it with a recursive query (see README).
CREATE VIEW parentage AS
    SELECT id AS child_id, parent1_id AS parent_id, experiment_id, generation FROM individuals WHERE parent1_id IS NOT NULL
    UNION ALL
    SELECT id AS child_id, parent2_id AS parent_id, experiment_id, generation FROM individuals WHERE parent2_id IS NOT NULL;
