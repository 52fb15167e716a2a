-- heredity run database, schema 2: the trait each experiment selected on, and a code for every failure.

-- Before schema 2 the fitness was always the speed.
ALTER TABLE experiments ADD COLUMN fitness TEXT NOT NULL DEFAULT 'speed';

-- What kind of failure, so failures can be grouped by cause (lineage::FailureCode); `failure` keeps the text.
ALTER TABLE individuals ADD COLUMN failure_code TEXT;
UPDATE individuals SET failure_code = CASE
        WHEN failure LIKE 'simulation failed:%' THEN 'simulation'
        WHEN failure LIKE 'rejected by %' THEN 'rejected'
        WHEN failure LIKE 'worker sent an invalid response:%' THEN 'invalid_response'
        WHEN failure LIKE 'gave up after %' THEN 'gave_up'
        ELSE 'other'
    END
    WHERE status = 'failed';

UPDATE meta SET value = '2' WHERE key = 'schema';
