# Hydra's default job logging, but "[dvs_rg] run folder: ..." lines on the console, and
# train.log made at its first line (a refused command leaves no file).
version: 1
formatters:
  simple:
    format: '[%(asctime)s][%(name)s][%(levelname)s] - %(message)s'
  console:
    format: '[%(name)s] %(message)s'
handlers:
  console:
    class: logging.StreamHandler
    formatter: console
    stream: ext://sys.stdout
  file:
    class: logging.FileHandler
    formatter: simple
    filename: ${hydra.runtime.output_dir}/${hydra.job.name}.log
    delay: true
root:
  level: INFO
  handlers: [console, file]

disable_existing_loggers: false
