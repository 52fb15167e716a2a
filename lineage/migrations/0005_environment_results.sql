-- heredity run database, schema 5: each individual's evaluation in each environment of its experiment's list.

-- Written only for experiments with a list of environments (the config's `environments`), in the same
-- transaction as the individual's own row, whose traits are then the mean over the environments and whose
-- fitness is the config's `environment_fitness` of theirs. The trait columns are the individuals table's.
CREATE TABLE environment_results (
    individual_id  INTEGER NOT NULL REFERENCES individuals (id),
    environment    INTEGER NOT NULL,              -- index in the experiment's list
    name           TEXT    NOT NULL,              -- the entry's name
    status         TEXT    NOT NULL CHECK (status IN ('ok', 'failed')),
    failure        TEXT,
    failure_code   TEXT,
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
    attempts       INTEGER NOT NULL,
    worker         TEXT,
    wall_seconds   REAL,
    PRIMARY KEY (individual_id, environment)
) WITHOUT ROWID;

UPDATE meta SET value = '5' WHERE key = 'schema';
