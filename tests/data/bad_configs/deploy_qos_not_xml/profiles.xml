this is not xml <<<
