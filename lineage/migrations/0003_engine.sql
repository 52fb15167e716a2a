-- heredity run database, schema 3: the engine each run was evaluated with.

-- sim::ENGINE of the master that created (or last resumed) the run: the hash of the simulating source and the
-- target. NULL for runs written before schema 3, whose engine is unknown.
ALTER TABLE experiments ADD COLUMN engine TEXT;

UPDATE meta SET value = '3' WHERE key = 'schema';
